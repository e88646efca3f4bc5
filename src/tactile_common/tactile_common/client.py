"""Synchronous service calls from one rclpy node, every wait bounded in time.

The demo, the tests and the benchmarks call the graph's services the same way: a node on
its own single-threaded executor sends a request and spins until the reply comes or the
attempt's timeout passes. A late reply is dropped (``remove_pending_request``), never
delivered to a later call. Repeating a request is the caller's decision (``attempts``):
only an idempotent one (a read, an explore carrying a ``request_id``) may be sent again.
Actions go the same way (``send_goal``, ``wait_result``, ``cancel_goal``): each step waits
at most its timeout; a goal is never re-sent, since a lost acceptance may still run it.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import rclpy
from rclpy.action import ActionClient
from rclpy.action.client import ClientGoalHandle
from rclpy.client import Client
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node


class SyncClient:
    """One node, its executor, and synchronous calls with per-attempt timeouts.

    ``step_s`` is the longest single ``spin_once`` wait: it bounds how far a deadline can
    be overshot, not the latency of a reply (``spin_once`` returns as soon as work is done).
    """

    def __init__(self, name: str, context: Context | None = None, step_s: float = 0.05) -> None:
        self.node: Node = rclpy.create_node(name, context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.step_s = step_s
        self._clients: dict[str, Client] = {}
        self._actions: dict[str, ActionClient] = {}

    def client(self, srv_type: Any, name: str) -> Client:
        """The node's client of service ``name`` (created once)."""
        found = self._clients.get(name)
        if found is None:
            found = self._clients[name] = self.node.create_client(srv_type, name)
        return found

    def forget_services(self) -> None:
        """Drop the clients, e.g. after the server process was killed and restarted."""
        for client in self._clients.values():
            self.node.destroy_client(client)
        self._clients.clear()

    @staticmethod
    def wait_for_service(client: Client, timeout_s: float) -> None:
        """Block until the service appears; TimeoutError after ``timeout_s``."""
        deadline = time.monotonic() + timeout_s
        while not client.wait_for_service(timeout_sec=min(0.2, timeout_s)):
            if time.monotonic() > deadline:
                raise TimeoutError(f"service {client.srv_name} did not appear within "
                                   f"{timeout_s:g} s")

    def call_service(
        self, client: Client, request: Any, timeout_s: float, attempts: int = 1,
        on_lost: Callable[[int], None] | None = None,
    ) -> tuple[Any, int]:
        """Send ``request`` up to ``attempts`` times, each waiting ``timeout_s`` for the reply.

        Returns (response, attempts that timed out). ``on_lost(attempt)`` is told before
        each resend. TimeoutError after the last attempt, naming the service.

        A spin_once loop, not Executor.spin_until_future_complete: in rclpy 7.1 (Jazzy)
        every call of the latter leaves tasks behind in the executor (ros2/rclpy#1374), so
        each later call gets slower (measured: Trigger p50 2.8 -> 5.3 -> 8.0 ms over three
        blocks of 100 calls).
        """
        for attempt in range(1, attempts + 1):
            future = client.call_async(request)
            deadline = time.monotonic() + timeout_s
            while not future.done() and time.monotonic() < deadline:
                self.executor.spin_once(timeout_sec=min(self.step_s, timeout_s))
            if future.done():
                return future.result(), attempt - 1
            client.remove_pending_request(future)  # a late reply is dropped, not delivered
            if attempt < attempts and on_lost is not None:
                on_lost(attempt)
        raise TimeoutError(f"service {client.srv_name} did not answer within {timeout_s:g} s "
                           f"({attempts} attempt(s))")

    def action_client(self, action_type: Any, name: str) -> ActionClient:
        """The node's client of action ``name`` (created once)."""
        found = self._actions.get(name)
        if found is None:
            found = self._actions[name] = ActionClient(self.node, action_type, name)
        return found

    def wait_for_action_server(self, client: ActionClient, timeout_s: float) -> None:
        """Block until the action server appears; TimeoutError after ``timeout_s``."""
        self.spin_until(client.server_is_ready, timeout_s,
                        f"action server {self._action_name(client)}")

    def _action_name(self, client: ActionClient) -> str:
        return next((n for n, c in self._actions.items() if c is client), "(unnamed)")

    def send_goal(self, client: ActionClient, goal: Any, timeout_s: float,
                  feedback: Callable[[Any], None] | None = None) -> ClientGoalHandle:
        """Send ``goal`` once and wait up to ``timeout_s`` for the server to accept or reject
        it (``handle.accepted``); ``feedback`` gets each feedback message. TimeoutError when
        no answer came (the goal may still run: do not send it again blindly)."""
        future = client.send_goal_async(
            goal, feedback_callback=None if feedback is None else
            (lambda msg: feedback(msg.feedback)))
        self.spin_until(future.done, timeout_s,
                        f"action server {self._action_name(client)} to accept the goal")
        handle: ClientGoalHandle = future.result()
        return handle

    def wait_result(self, handle: ClientGoalHandle, timeout_s: float) -> tuple[int, Any]:
        """(status, result) of an accepted goal, waiting up to ``timeout_s``; the status is
        action_msgs' GoalStatus (STATUS_SUCCEEDED, _CANCELED, _ABORTED)."""
        future = handle.get_result_async()
        self.spin_until(future.done, timeout_s, "the goal's result")
        response = future.result()
        return int(response.status), response.result

    def cancel_goal(self, handle: ClientGoalHandle, timeout_s: float) -> Any:
        """Ask the server to cancel the goal; its CancelGoal response within ``timeout_s``."""
        future = handle.cancel_goal_async()
        self.spin_until(future.done, timeout_s, "the cancel response")
        return future.result()

    def spin_until(self, condition: Callable[[], bool], timeout_s: float, what: str,
                   fail: bool = True) -> None:
        """Spin until condition() holds; on timeout raise TimeoutError (or, with
        fail=False, return)."""
        deadline = time.monotonic() + timeout_s
        while not condition():
            if time.monotonic() > deadline:
                if not fail:
                    return
                raise TimeoutError(f"timed out after {timeout_s:g} s waiting for {what}")
            self.executor.spin_once(timeout_sec=self.step_s)

    def spin_for(self, seconds: float, step_s: float | None = None) -> None:
        """Spin (handle callbacks) for ``seconds``."""
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=self.step_s if step_s is None else step_s)

    def close(self) -> None:
        """Shut the executor down, then destroy the action clients and the node (nothing
        spins on them any more)."""
        self.executor.shutdown()
        for action in self._actions.values():
            action.destroy()
        self.node.destroy_node()
