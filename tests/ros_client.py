"""A small synchronous client for the graph's services and topics, used by the tests."""

from __future__ import annotations

import time
import uuid
from collections.abc import Callable
from typing import Any

import rclpy
from rclpy.context import Context
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

LEARNER = "/transfer_learner/"


class RosClient:
    """Service calls and topic collection on one context (the test's domain)."""

    def __init__(self, context: Context, name: str = "test_client") -> None:
        self.context = context
        self.node: Node = rclpy.create_node(name, context=context)
        self._clients: dict[str, Any] = {}
        self.executor = rclpy.executors.SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)

    def collect(self, msg_type: Any, topic: str, qos: QoSProfile | None = None) -> list[Any]:
        """Subscribe and return the list the messages are appended to."""
        received: list[Any] = []
        profile = qos or QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        self.node.create_subscription(msg_type, topic, received.append, profile)
        return received

    def call(self, srv_type: Any, name: str, timeout_s: float = 60.0, **fields: Any) -> Any:
        """Call a service (waiting for it to appear) and return the response."""
        client = self._clients.get(name)
        fresh = client is None
        if client is None:
            client = self._clients[name] = self.node.create_client(srv_type, name)
        deadline = time.monotonic() + timeout_s
        while not client.wait_for_service(timeout_sec=0.2):
            if time.monotonic() > deadline:
                raise TimeoutError(f"service {name} did not appear within {timeout_s} s")
        if fresh:
            # Seeing the server's request reader does not mean it sees our response reader
            # yet; a first request sent at once can go unanswered. Let discovery settle.
            self.spin_for(0.5)
        future = client.call_async(srv_type.Request(**fields))
        deadline = time.monotonic() + timeout_s
        # spin_once, not spin_until_future_complete: the latter leaves a task behind per
        # call in this rclpy (ros2/rclpy#1374) and slows every later call.
        while not future.done() and time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.05)
        if not future.done():
            client.remove_pending_request(future)  # a late reply is dropped
            raise TimeoutError(f"service {name} did not answer within {timeout_s} s")
        return future.result()

    def forget_services(self) -> None:
        """Drop the service clients, e.g. after the server process was killed and restarted."""
        for client in self._clients.values():
            self.node.destroy_client(client)
        self._clients.clear()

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

    def spin_until(
        self, condition: Callable[[], bool], timeout_s: float, what: str, fail: bool = True
    ) -> None:
        """Spin until condition() holds; on timeout raise (or, with fail=False, return)."""
        deadline = time.monotonic() + timeout_s
        while not condition():
            if time.monotonic() > deadline:
                if not fail:
                    return
                raise TimeoutError(f"timed out after {timeout_s} s waiting for {what}")
            self.executor.spin_once(timeout_sec=0.05)

    def spin_for(self, seconds: float) -> None:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.02)

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
