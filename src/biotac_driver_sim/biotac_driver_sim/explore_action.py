"""The ``~/explore_object`` action server of the simulated hand (rclpy wiring only).

Goal: an object, a trial count, whether to publish the label; one feedback per ended trial,
in trial order; the result lists the goal's trial ids. The bookkeeping is the library's
:class:`~biotac_driver_sim.goals.ExploreGoals`; this module turns it into an
``rclpy.action.ActionServer`` in the documented way (goal and cancel callbacks, a
reentrant group on a multi-threaded executor, since each execute waits for the frame
timer's end events). A real hand's driver offers the same action, so an application that
uses it runs unchanged on hardware.

Concurrent goals are queued: their trials run in the order the goals were accepted, up to
MAX_ACTIVE_GOALS at once; beyond that a goal is rejected. A bad request (unknown object,
trial count out of range) is accepted and aborted with the reason in ``message``, since a
rejection carries no text.
"""

from __future__ import annotations

import time

from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.action.server import ServerGoalHandle
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node

from biotac_driver_sim.errors import SimulatorError
from biotac_driver_sim.goals import MAX_ACTIVE_GOALS, ExploreGoals
from tactile_interfaces.action import ExploreObject

POLL_S = 0.1
"""Longest wait for an end event before the execute loop looks at cancel and its deadline."""


class ExploreObjectServer:
    """Serves ``<node>/explore_object`` over ``goals``."""

    def __init__(self, node: Node, goals: ExploreGoals) -> None:
        self._node = node
        self._goals = goals
        self._server = ActionServer(
            node, ExploreObject, "~/explore_object", execute_callback=self._execute,
            goal_callback=self._on_goal, cancel_callback=self._on_cancel,
            callback_group=ReentrantCallbackGroup())

    def _on_goal(self, _goal: ExploreObject.Goal) -> GoalResponse:
        if self._goals.active >= MAX_ACTIVE_GOALS:
            self._node.get_logger().warning(
                f"explore_object goal rejected: {MAX_ACTIVE_GOALS} goals are running")
            return GoalResponse.REJECT
        return GoalResponse.ACCEPT

    def _on_cancel(self, _handle: ServerGoalHandle) -> CancelResponse:
        return CancelResponse.ACCEPT

    def _execute(self, handle: ServerGoalHandle) -> ExploreObject.Result:
        goal: ExploreObject.Goal = handle.request
        key = bytes(handle.goal_id.uuid)
        result = ExploreObject.Result()
        try:
            ids, limit_s = self._goals.start(
                key, goal.object_name, int(goal.n_trials), bool(goal.publish_label))
        except SimulatorError as exc:
            handle.abort()
            result.message = f"explore_object refused: {exc}"
            return result
        result.trial_ids = list(ids)
        deadline = time.monotonic() + limit_s
        what = f"{len(ids)} trial(s) of {goal.object_name}"
        try:
            while not self._goals.complete(key):
                if handle.is_cancel_requested:
                    dropped = self._goals.cancel(key)
                    handle.canceled()
                    result.message = (f"cancelled: {len(dropped)} of {what} dropped before "
                                      "they started (a running trial finishes on the stream)")
                    return result
                if time.monotonic() > deadline:
                    handle.abort()
                    result.message = (f"{what} did not end within {limit_s:.0f} s; the "
                                      "stream is stalled (is the machine overloaded?)")
                    return result
                self._feedback(handle, key, POLL_S)
            self._feedback(handle, key, 0.0)  # an end filed after the last wait
            handle.succeed()
            result.success = True
            result.message = f"explored {what}"
            return result
        finally:
            result.trials_finished = list(self._goals.finish(key))

    def _feedback(self, handle: ServerGoalHandle, key: bytes, timeout_s: float) -> None:
        for done in self._goals.wait(key, timeout_s):
            handle.publish_feedback(ExploreObject.Feedback(
                trial_id=done.trial_id, trials_done=done.done, trials_total=done.total))
