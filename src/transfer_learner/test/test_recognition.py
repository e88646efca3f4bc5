"""A recognise goal's bookkeeping (trial matching, timeouts, combined scores) and the grid
search's progress callback, without ROS."""

from __future__ import annotations

import math

import numpy as np
import pytest
from transfer_learner.errors import CancelledError
from transfer_learner.lssvm import LSSVMGridSearch
from transfer_learner.recognition import RecognitionGoal, combine
from transfer_learner.results import Classification


def _answer(classes, scores) -> Classification:
    return Classification("", tuple(classes), tuple(scores), 0.0, False, (), ())


def test_combine_averages_each_class_over_the_trials_that_scored_it():
    out = combine([_answer("ab", [1.0, 0.0]), _answer("ab", [0.0, 0.5]),
                   _answer("abc", [0.5, 0.4, 3.0])], unknown_threshold=0.0)
    assert out.classes == ("a", "b", "c")
    assert out.scores == pytest.approx((0.5, 0.3, 3.0))
    assert out.label == "c"
    assert out.confidence == pytest.approx(1.0 / sum(math.exp(s - 3.0) for s in out.scores))
    assert not out.unknown
    assert combine([_answer("ab", [0.1, -1.0])], unknown_threshold=0.5).unknown
    with pytest.raises(ValueError, match="no trial"):
        combine([], 0.0)


class _Clock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def test_descriptors_are_matched_by_trial_id_in_trial_order_even_when_early():
    clock = _Clock()
    goal: RecognitionGoal[str] = RecognitionGoal(2, 5.0, 60.0, clock)
    goal.descriptor(7, "other goal's")  # never ours: kept aside, not answered
    goal.descriptor(4, "d4")  # overtook the feedback of its trial
    assert goal.next(0.0).trial_id is None
    goal.trial_ended(3)
    goal.trial_ended(4)
    step = goal.next(0.0)
    assert (step.trial_id, step.item) == (4, "d4")  # 3's descriptor is not there yet
    goal.mark_answered(4)
    goal.descriptor(3, "d3")
    step = goal.next(0.0)
    assert (step.trial_id, step.item) == (3, "d3")
    goal.mark_answered(3)
    assert not goal.next(0.0).done  # the exploration has not finished yet
    goal.exploration_finished(True, "", [3, 4])
    assert goal.next(0.0).done
    assert goal.answered == (4, 3)


def test_a_missing_descriptor_fails_the_goal_naming_the_trial_after_its_timeout():
    clock = _Clock()
    goal: RecognitionGoal[str] = RecognitionGoal(2, 5.0, 60.0, clock)
    goal.trial_ended(11)
    clock.t += 4.9
    assert not goal.next(0.0).failure
    clock.t += 0.2
    failure = goal.next(0.0).failure
    assert "trial(s) 11" in failure and "5 s" in failure
    assert "texture_features_node" in failure


def test_exploration_failure_and_stall_stop_the_goal():
    clock = _Clock()
    goal: RecognitionGoal[str] = RecognitionGoal(1, 5.0, 60.0, clock)
    goal.exploration_finished(False, "unknown object 'banana'", [])
    assert goal.next(0.0).failure == "the exploration failed: unknown object 'banana'"
    stalled: RecognitionGoal[str] = RecognitionGoal(1, 5.0, 60.0, clock)
    clock.t += 61.0
    assert "no ended trial for 60 s" in stalled.next(0.0).failure


def test_grid_search_reports_each_candidate_and_a_raising_callback_cancels(blobs):
    rng = np.random.default_rng(0)
    X, y = blobs(rng.normal(size=(3, 4)) * 3, 10, rng)
    seen: list[tuple[int, int]] = []
    search = LSSVMGridSearch(gammas=[0.1, 0.2], cs=[1.0, 10.0, 100.0])
    search.fit(X, y, lambda done, total: seen.append((done, total)))
    assert seen == [(k, 6) for k in range(1, 7)]
    kfold: list[tuple[int, int]] = []
    LSSVMGridSearch(gammas=[0.1, 0.2], cs=[1.0, 10.0], selection="kfold").fit(
        X, y, lambda done, total: kfold.append((done, total)))
    assert kfold == [(2, 4), (4, 4)]

    def cancel(done: int, total: int) -> None:
        if done == 2:
            raise CancelledError("cancelled")

    fresh = LSSVMGridSearch(gammas=[0.1, 0.2], cs=[1.0, 10.0, 100.0])
    with pytest.raises(CancelledError):
        fresh.fit(X, y, cancel)
    assert not hasattr(fresh, "model_")
