"""The learner node's actions (rclpy wiring only): ``~/recognize_object`` and ``~/fit_priors``.

recognize_object drives the hand's ``/biotac_sim/explore_object`` action (a real hand's
driver offers the same one), waits for the goal's own descriptors on
``/texture_features/descriptors`` (matched by trial id: the node hands every descriptor to
:meth:`LearnerActions.descriptor`) and answers from the learner, one feedback per trial and
the scores combined over the trials (:mod:`transfer_learner.recognition` holds that logic).
With a ``label`` each trial is also learned as a task sample. One recognize goal runs at a
time (the hand holds one object): a second one is rejected while it runs.

fit_priors is train_priors as an action: feedback after the (gamma, C) candidates of the
grid, and cancel, which leaves the previous priors untouched. It shares train_priors' "one
training at a time": a goal while any training runs is aborted with that reason.

Both servers and the explore client are in one reentrant callback group on the node's
multi-threaded executor, since an execute callback waits for other callbacks (the
explore client's feedback and result, the descriptor subscription), as the ros2/examples
action servers do with ``ReentrantCallbackGroup`` + ``MultiThreadedExecutor``.
"""

from __future__ import annotations

import math
import threading
import time
from typing import Any, Protocol

from rclpy.action import ActionClient, ActionServer, CancelResponse, GoalResponse
from rclpy.action.client import ClientGoalHandle
from rclpy.action.server import ServerGoalHandle
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from rclpy.task import Future

from tactile_interfaces.action import ExploreObject, FitPriors, RecognizeObject
from transfer_learner.errors import CancelledError, LearnerError
from transfer_learner.lssvm import Progress
from transfer_learner.recognition import RecognitionGoal, combine
from transfer_learner.results import Classification
from transfer_learner.state import PriorTrainingResult

ACTION_THREADS = 2
"""Executor threads the actions may hold while they wait (one goal of each)."""
EXPLORE_ACTION = "/biotac_sim/explore_object"
MAX_RECOGNIZE_TRIALS = 100
DEFAULT_DESCRIPTOR_TIMEOUT_S = 10.0
"""Longest wait for a trial's descriptor after the hand reports the trial ended."""
MAX_DESCRIPTOR_TIMEOUT_S = 600.0
STALL_S = 120.0
"""A goal whose exploration reports no ended trial for this long is aborted."""
SERVER_TIMEOUT_S = 5.0
"""Longest wait for the explore action server, and for it to accept a goal."""
POLL_S = 0.1
FEEDBACK_PERIOD_S = 0.05
"""fit_priors publishes at most one feedback per period (and always the last one)."""


class LearnerHost(Protocol):
    """What the actions need of the learner node."""

    def recognition_refusal(self, label: str) -> str: ...

    def classify_values(self, values: Any, names: list[str]) -> Classification | None: ...

    def learn_values(self, values: Any, names: list[str], label: str) -> None: ...

    def fit_priors(self, req: Any, progress: Progress | None = None
                   ) -> tuple[PriorTrainingResult, str]: ...

    @property
    def unknown_threshold(self) -> float: ...


def fill_training(res: Any, result: PriorTrainingResult, message: str) -> None:
    """Fill a TrainPriors response or a FitPriors result (the same fields)."""
    res.priors = list(result.priors)
    res.gamma = float(result.gamma)
    res.c = float(result.C)
    res.selection_accuracy = float(result.selection_accuracy)
    res.n_samples = int(result.n_samples)
    res.message = message


def _wait(future: Future, timeout_s: float) -> bool:
    """Block this executor thread until ``future`` is done (other threads complete it)."""
    done = threading.Event()
    future.add_done_callback(lambda _f: done.set())
    return done.wait(timeout_s)


class LearnerActions:
    """The two action servers of one learner node and the explore client behind one."""

    def __init__(self, node: Node, host: LearnerHost) -> None:
        self._node = node
        self._host = host
        self._lock = threading.Lock()
        self._recognizing = False
        self._goal: RecognitionGoal[Any] | None = None
        group = ReentrantCallbackGroup()
        self._explore = ActionClient(node, ExploreObject, EXPLORE_ACTION, callback_group=group)
        self._recognize_server = ActionServer(
            node, RecognizeObject, "~/recognize_object", execute_callback=self._recognize,
            goal_callback=self._on_recognize_goal, cancel_callback=self._on_cancel,
            callback_group=group)
        self._fit_server = ActionServer(
            node, FitPriors, "~/fit_priors", execute_callback=self._fit,
            goal_callback=self._on_fit_goal, cancel_callback=self._on_cancel,
            callback_group=group)

    def descriptor(self, msg: Any) -> None:
        """Every descriptor the node receives; a running goal keeps what may be its own."""
        goal = self._goal
        if goal is not None:
            goal.descriptor(int(msg.trial_id), msg)

    @staticmethod
    def _on_cancel(_handle: ServerGoalHandle) -> CancelResponse:
        return CancelResponse.ACCEPT

    # -- recognize_object ----------------------------------------------------------------
    def _on_recognize_goal(self, _goal: RecognizeObject.Goal) -> GoalResponse:
        with self._lock:
            if self._recognizing:
                self._node.get_logger().warning(
                    "recognize_object goal rejected: another one is running")
                return GoalResponse.REJECT
            self._recognizing = True
        return GoalResponse.ACCEPT

    def _recognize(self, handle: ServerGoalHandle) -> RecognizeObject.Result:
        result = RecognizeObject.Result()
        explore: list[ClientGoalHandle] = []
        try:
            failure = self._run_recognition(handle, result, explore)
        except LearnerError as exc:
            failure = str(exc)
        finally:
            self._goal = None
            with self._lock:
                self._recognizing = False
        if failure and explore and explore[0].status not in _FINISHED:
            explore[0].cancel_goal_async()  # the hand need not go on for a dead goal
        if isinstance(failure, CancelledError):
            handle.canceled()
            result.message = str(failure)
        elif failure:
            handle.abort()
            result.message = f"recognize_object: {failure}"
            self._node.get_logger().warning(result.message)
        else:
            handle.succeed()
            result.success = True
        return result

    def _run_recognition(self, handle: ServerGoalHandle, result: RecognizeObject.Result,
                         explore: list[ClientGoalHandle]) -> str | CancelledError:
        """Fill ``result``; return "" on success, else the reason (a CancelledError when
        cancelled)."""
        goal: RecognizeObject.Goal = handle.request
        n = int(goal.n_trials)
        if not 1 <= n <= MAX_RECOGNIZE_TRIALS:
            return f"n_trials must be in [1, {MAX_RECOGNIZE_TRIALS}], got {n}"
        timeout_s = float(goal.descriptor_timeout_s) or DEFAULT_DESCRIPTOR_TIMEOUT_S
        if not (math.isfinite(timeout_s) and 0.0 < timeout_s <= MAX_DESCRIPTOR_TIMEOUT_S):
            return (f"descriptor_timeout_s must be in (0, {MAX_DESCRIPTOR_TIMEOUT_S:g}] s "
                    f"(0: {DEFAULT_DESCRIPTOR_TIMEOUT_S:g} s), got {goal.descriptor_timeout_s}")
        refusal = self._host.recognition_refusal(goal.label)
        if refusal:
            return refusal
        tracker: RecognitionGoal[Any] = RecognitionGoal(n, timeout_s, STALL_S)
        self._goal = tracker
        failure = self._start_exploration(goal, n, tracker, explore)
        if failure:
            return failure
        answers: list[Classification] = []
        while True:
            if handle.is_cancel_requested:
                done = tracker.answered
                result.trial_ids = list(done)
                return CancelledError(f"cancelled after {len(done)} of {n} trial(s); "
                                      "the trials answered so far stay learned"
                                      if goal.label and done else
                                      f"cancelled after {len(done)} of {n} trial(s)")
            step = tracker.next(POLL_S)
            if step.failure:
                result.trial_ids = list(tracker.answered)
                return step.failure
            if step.done:
                break
            if step.trial_id is None:
                continue
            answer = self._answer(step.item, goal.label)
            tracker.mark_answered(step.trial_id)
            feedback = RecognizeObject.Feedback(
                trial_id=step.trial_id, trials_done=len(tracker.answered), trials_total=n)
            if answer is not None:
                answers.append(answer)
                feedback.trial_label = answer.label
                feedback.trial_confidence = answer.confidence
            handle.publish_feedback(feedback)
        result.trial_ids = list(tracker.answered)
        learned = f"; learned {n} trial(s) as {goal.label!r}" if goal.label else ""
        if not answers:
            result.message = f"nothing to recognise against before the first class{learned}"
            return ""
        combined = combine(answers, self._host.unknown_threshold)
        result.label = combined.label
        result.classes = list(combined.classes)
        result.scores = list(combined.scores)
        result.confidence = combined.confidence
        result.unknown = combined.unknown
        verdict = "unknown texture" if combined.unknown else f"recognised {combined.label}"
        result.message = (f"{verdict} (confidence {combined.confidence:.2f}) over "
                          f"{len(answers)} trial(s){learned}")
        return ""

    def _start_exploration(self, goal: RecognizeObject.Goal, n: int,
                           tracker: RecognitionGoal[Any],
                           explore: list[ClientGoalHandle]) -> str:
        """Send the explore goal; "" once accepted, else the reason."""
        if not self._explore.wait_for_server(timeout_sec=SERVER_TIMEOUT_S):
            return (f"the hand's {EXPLORE_ACTION} action is not available (waited "
                    f"{SERVER_TIMEOUT_S:g} s): is the hand's driver (biotac_sim_node) running?")
        sent = self._explore.send_goal_async(
            ExploreObject.Goal(object_name=goal.object_name, n_trials=n, publish_label=False),
            feedback_callback=lambda msg: tracker.trial_ended(int(msg.feedback.trial_id)))
        if not _wait(sent, SERVER_TIMEOUT_S):
            return f"{EXPLORE_ACTION} did not answer the goal within {SERVER_TIMEOUT_S:g} s"
        explore_handle: ClientGoalHandle = sent.result()
        if not explore_handle.accepted:
            return f"{EXPLORE_ACTION} rejected the goal (the hand is busy with other goals)"
        explore.append(explore_handle)

        def finished(future: Future) -> None:
            response = future.result()
            if response is None:
                tracker.fail(f"{EXPLORE_ACTION} gave no result")
                return
            res = response.result
            tracker.exploration_finished(bool(res.success), str(res.message), list(res.trial_ids))

        explore_handle.get_result_async().add_done_callback(finished)
        return ""

    def _answer(self, msg: Any, label: str) -> Classification | None:
        """Classify one descriptor, then learn it when the goal has a label."""
        values, names = list(msg.values), list(msg.names)
        try:
            answer = self._host.classify_values(values, names)
            if label:
                self._host.learn_values(values, names, label)
        except LearnerError as exc:
            raise LearnerError(f"trial {msg.trial_id}: {exc}") from None
        return answer

    # -- fit_priors ----------------------------------------------------------------------
    def _on_fit_goal(self, _goal: FitPriors.Goal) -> GoalResponse:
        return GoalResponse.ACCEPT

    def _fit(self, handle: ServerGoalHandle) -> FitPriors.Result:
        result = FitPriors.Result()
        last = [0.0]

        def progress(done: int, total: int) -> None:
            if handle.is_cancel_requested:
                raise CancelledError(
                    f"cancelled after {done} of {total} (gamma, C) candidates; the previous "
                    "priors are unchanged")
            now = time.monotonic()
            if done == total or now - last[0] >= FEEDBACK_PERIOD_S:
                last[0] = now
                handle.publish_feedback(
                    FitPriors.Feedback(candidates_done=done, candidates_total=total))

        try:
            fill_training(result, *self._host.fit_priors(handle.request, progress))
        except CancelledError as exc:
            handle.canceled()
            result.message = str(exc)
            return result
        except (LearnerError, OSError) as exc:
            handle.abort()
            result.message = f"fit_priors: {exc}"
            self._node.get_logger().warning(result.message)
            return result
        handle.succeed()
        result.success = True
        return result


_FINISHED = frozenset({4, 5, 6})
"""action_msgs GoalStatus SUCCEEDED, CANCELED, ABORTED."""
