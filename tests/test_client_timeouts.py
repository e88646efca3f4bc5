"""The graph's own clients never hang on a lost reply, and retry only what is safe.

A stand-in /biotac_sim/explore server in this process answers late or never; the demo's,
the tests' and the benchmarks' clients must give up within their timeout, and an explore
retried after a lost reply must be queued once (same request_id, the simulator library's
deduplication). A stand-in explore_object action server that never accepts, or never
finishes, a goal: the demo's goal gives up within its timeouts and is sent once.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

import pytest

pytestmark = pytest.mark.ros

LATE_S = 3.0
"""How late the stand-in server answers a request it 'loses'."""


class StandInExplore:
    """An explore service whose first ``lose`` replies come LATE_S late (or never, with
    ``forever``), served by the real ExplorationScheduler."""

    def __init__(self, context: Any, lose: int, forever: bool = False) -> None:
        import rclpy
        from biotac_driver_sim.objects import shipped_library
        from biotac_driver_sim.stream import ExplorationScheduler
        from rclpy.callback_groups import ReentrantCallbackGroup
        from rclpy.executors import MultiThreadedExecutor

        from tactile_interfaces.srv import Explore

        self.scheduler = ExplorationScheduler(shipped_library())
        self.requests: list[tuple[str, str]] = []
        self._lose = lose
        self._forever = forever
        self._lock = threading.Lock()
        self._release = threading.Event()
        self._in_flight = 0
        self.node = rclpy.create_node("biotac_sim", context=context)
        self.node.create_service(Explore, "/biotac_sim/explore", self._serve,
                                 callback_group=ReentrantCallbackGroup())
        self.executor = MultiThreadedExecutor(num_threads=4, context=context)
        self.executor.add_node(self.node)
        self._thread = threading.Thread(target=self.executor.spin, daemon=True)
        self._thread.start()

    def _serve(self, req: Any, res: Any) -> Any:
        with self._lock:
            self._in_flight += 1
            self.requests.append((req.object_name, req.request_id))
            lost = len(self.requests) <= self._lose
            answer = self.scheduler.submit(req.object_name, int(req.n_trials),
                                           bool(req.publish_label), req.request_id)
        if lost:
            self._release.wait(None if self._forever else LATE_S)
        with self._lock:
            self._in_flight -= 1
        res.success = True
        res.trial_ids = list(answer.trial_ids)
        return res

    def close(self) -> None:
        self._release.set()
        deadline = time.monotonic() + 5.0
        while self._in_flight and time.monotonic() < deadline:  # let held replies go out
            time.sleep(0.05)
        time.sleep(0.1)
        self.executor.shutdown(timeout_sec=5.0)
        self._thread.join(timeout=5.0)
        self.node.destroy_node()


@pytest.fixture
def stand_in(rclpy_context: Any) -> Iterator[Callable[..., StandInExplore]]:
    made: list[StandInExplore] = []

    def make(lose: int, forever: bool = False) -> StandInExplore:
        made.append(StandInExplore(rclpy_context, lose, forever))
        return made[-1]

    yield make
    for server in made:
        server.close()


def _timed(fn: Callable[[], Any]) -> tuple[BaseException | None, float]:
    t0 = time.monotonic()
    try:
        fn()
    except (TimeoutError, RuntimeError) as exc:
        return exc, time.monotonic() - t0
    return None, time.monotonic() - t0


def test_a_reply_that_never_comes_ends_each_client_call_within_its_timeout(
        stand_in, rclpy_context, domain_id, tmp_path):
    from ros_client import RosClient
    from tactile_bringup.demo import GraphClient

    from bench.harness import graph
    from tactile_interfaces.srv import Explore

    stand_in(lose=10**6, forever=True)
    tests_client = RosClient(rclpy_context, "tests_client")
    demo = GraphClient(rclpy_context, call_timeout_s=1.0)
    try:
        with graph(domain_id, tmp_path) as bench:
            exc, took = _timed(lambda: tests_client.call(Explore, "/biotac_sim/explore", 1.0,
                                                         object_name="apple", n_trials=1))
            assert isinstance(exc, TimeoutError) and took < 5.0, (exc, took)
            # The stand-in under the name of a read the demo may repeat (get_status).
            demo.clients["get_status"] = demo.client(Explore, "/biotac_sim/explore")
            exc, took = _timed(lambda: demo.call("get_status", object_name="apple", n_trials=1))
            assert isinstance(exc, RuntimeError) and "did not answer" in str(exc), exc
            assert took < 3 * 1.0 + 3.0 and demo.retries == 2
            exc, took = _timed(lambda: bench.client.explore("apple", 1, timeout_s=1.0, attempts=2))
            assert isinstance(exc, TimeoutError) and took < 2 * 1.0 + 3.0, (exc, took)
    finally:
        demo.close()
        tests_client.close()


def test_a_non_idempotent_demo_call_is_not_sent_twice(stand_in, rclpy_context):
    from tactile_bringup.demo import GraphClient

    from tactile_interfaces.srv import Explore

    server = stand_in(lose=10**6, forever=True)
    demo = GraphClient(rclpy_context, call_timeout_s=1.0)
    # The stand-in explore server under the name of a call that is not safe to repeat:
    # the demo sends it once and reports the lost reply.
    demo.clients["add_sample"] = demo.client(Explore, "/biotac_sim/explore")
    try:
        assert demo.clients["add_sample"].wait_for_service(timeout_sec=10.0)
        with pytest.raises(RuntimeError, match="1 attempt"):
            demo.call("add_sample", object_name="apple", n_trials=1)
        assert len(server.requests) == 1 and demo.retries == 0
    finally:
        demo.close()


class StandInExploreAction:
    """An explore_object action server that holds each goal's acceptance (``accept`` False)
    or accepts and never finishes it, counting the goals and cancels it sees."""

    def __init__(self, context: Any, accept: bool) -> None:
        import rclpy
        from rclpy.action import ActionServer, CancelResponse, GoalResponse
        from rclpy.callback_groups import ReentrantCallbackGroup
        from rclpy.executors import MultiThreadedExecutor

        from tactile_interfaces.action import ExploreObject

        self.goals = 0
        self.cancels = 0
        self._accept = accept
        self._release = threading.Event()
        self._goal_response = GoalResponse
        self._cancel_response = CancelResponse
        self._result = ExploreObject.Result
        self.node = rclpy.create_node("biotac_sim", context=context)
        self.server = ActionServer(
            self.node, ExploreObject, "/biotac_sim/explore_object", self._execute,
            goal_callback=self._on_goal, cancel_callback=self._on_cancel,
            callback_group=ReentrantCallbackGroup())
        self.executor = MultiThreadedExecutor(num_threads=4, context=context)
        self.executor.add_node(self.node)
        self._thread = threading.Thread(target=self.executor.spin, daemon=True)
        self._thread.start()

    def _on_goal(self, _goal: Any) -> Any:
        self.goals += 1
        if not self._accept:
            self._release.wait(10.0)
        return self._goal_response.ACCEPT

    def _on_cancel(self, _handle: Any) -> Any:
        self.cancels += 1
        return self._cancel_response.ACCEPT

    def _execute(self, handle: Any) -> Any:
        self._release.wait(10.0)
        handle.abort()
        return self._result()

    def close(self) -> None:
        self._release.set()
        time.sleep(0.2)
        self.executor.shutdown(timeout_sec=5.0)
        self._thread.join(timeout=5.0)
        self.node.destroy_node()


@pytest.mark.parametrize(("accept", "reason"), [(False, "to accept the goal"),
                                                (True, "no result within 1 s")])
def test_a_demo_goal_gives_up_within_its_timeouts_and_is_sent_once(
        rclpy_context, accept, reason):
    from tactile_bringup.demo import GraphClient

    server = StandInExploreAction(rclpy_context, accept)
    demo = GraphClient(rclpy_context, call_timeout_s=1.0)
    try:
        demo.wait_for_action_server(demo.actions["explore_object"], 10.0)
        demo.spin_for(0.5, 0.02)
        exc, took = _timed(lambda: demo.run_goal("explore_object", 1.0, object_name="apple"))
        assert isinstance(exc, RuntimeError) and reason in str(exc), exc
        assert took < 1.0 + 1.0 + 3.0, took
        assert server.goals == 1  # never sent again: a late acceptance may still run it
        if accept:
            demo.spin_until(lambda: server.cancels == 1, 5.0, "the cancel of the dead goal")
    finally:
        demo.close()
        server.close()


def test_the_bench_client_retries_a_lost_explore_reply_with_the_same_request_id(
        stand_in, domain_id, tmp_path):
    from bench.harness import graph

    server = stand_in(lose=1)
    with graph(domain_id, tmp_path) as bench:
        res, lost = bench.client.explore("soap", 2, timeout_s=1.0)
    assert res.success and lost >= 1 and list(res.trial_ids) == [0, 1]
    assert len({rid for _, rid in server.requests}) == 1
    assert server.scheduler.pending_trials == 2
