"""A small synchronous client for the graph's services and topics, used by the tests."""

from __future__ import annotations

import time
import uuid
from typing import Any

from rclpy.context import Context
from rclpy.qos import QoSProfile, ReliabilityPolicy
from tactile_common.client import SyncClient

LEARNER = "/transfer_learner/"


class RosClient(SyncClient):
    """Service calls and topic collection on one context (the test's domain)."""

    def __init__(self, context: Context, name: str = "test_client") -> None:
        super().__init__(name, context)
        self.context = context

    def collect(self, msg_type: Any, topic: str, qos: QoSProfile | None = None) -> list[Any]:
        """Subscribe and return the list the messages are appended to."""
        received: list[Any] = []
        profile = qos or QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        self.node.create_subscription(msg_type, topic, received.append, profile)
        return received

    def call(self, srv_type: Any, name: str, timeout_s: float = 60.0, **fields: Any) -> Any:
        """Call a service once (waiting for it to appear) and return the response."""
        fresh = name not in self._clients
        client = self.client(srv_type, name)
        self.wait_for_service(client, timeout_s)
        if fresh:
            # Seeing the server's request reader does not mean it sees our response reader
            # yet; a first request sent at once can go unanswered. Let discovery settle.
            self.spin_for(0.5, 0.02)
        response, _ = self.call_service(client, srv_type.Request(**fields), timeout_s)
        return response

    def call_retrying(
        self, srv_type: Any, name: str, timeout_s: float = 60.0, **fields: Any
    ) -> Any:
        """Call until answered: a request sent before discovery settles can be lost.

        Only for idempotent calls (a read, or an explore carrying a request_id: see
        :meth:`explore`); a repeated add_sample would add the sample twice.
        """
        deadline = time.monotonic() + timeout_s
        while True:
            try:
                return self.call(srv_type, name, timeout_s=5.0, **fields)
            except TimeoutError:
                if time.monotonic() > deadline:
                    raise
                self.forget_services()

    def explore(self, object_name: str, n_trials: int, publish_label: bool = True,
                timeout_s: float = 60.0) -> Any:
        """/biotac_sim/explore, retried after a lost reply with the same request_id, so the
        trials are queued once however many attempts it takes."""
        from tactile_interfaces.srv import Explore

        return self.call_retrying(Explore, "/biotac_sim/explore", timeout_s=timeout_s,
                                  object_name=object_name, n_trials=n_trials,
                                  publish_label=publish_label, request_id=uuid.uuid4().hex)

    def wait_for_subscribers(self, topic: str, count: int, timeout_s: float = 60.0) -> None:
        """Block until ``count`` nodes subscribe ``topic`` (so nothing published is lost)."""
        self.spin_until(lambda: self.node.count_subscribers(topic) >= count, timeout_s,
                        f"{count} subscriber(s) of {topic}")

    def goal(self, action_type: Any, name: str, timeout_s: float = 30.0,
             **fields: Any) -> tuple[Any, list[Any]]:
        """Send one goal (waiting for the server), return (goal handle, feedback list)."""
        fresh = name not in self._actions
        client = self.action_client(action_type, name)
        self.wait_for_action_server(client, timeout_s)
        if fresh:
            self.spin_for(0.5, 0.02)  # as for a service: let discovery settle first
        feedback: list[Any] = []
        handle = self.send_goal(client, action_type.Goal(**fields), timeout_s, feedback.append)
        return handle, feedback
