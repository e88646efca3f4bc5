"""Explore goals over the scheduler: end events filed per goal, cancel, limits."""

from __future__ import annotations

import pytest
from biotac_driver_sim.errors import SimulatorError
from biotac_driver_sim.goals import MAX_ACTIVE_GOALS, ExploreGoals, TrialDone
from biotac_driver_sim.stream import ExplorationScheduler

from biotac_driver_sim.config import SynthesisConfig

FAST = SynthesisConfig(sliding_duration_s=0.5)


def _goals(library) -> ExploreGoals:
    s = ExplorationScheduler(library, FAST, seed=1, rest_s=0.05, approach_s=0.05,
                             release_s=0.05)
    return ExploreGoals(s, time_scale=2.0)


def _run_until_idle(goals: ExploreGoals, limit: int = 2000) -> None:
    for _ in range(limit):
        if goals.tick().phase == "idle" and goals.pending_trials == 0:
            return
    raise AssertionError("the stream did not become idle")


def test_each_goal_gets_its_own_trial_ends_in_order(library):
    goals = _goals(library)
    a, limit_s = goals.start("a", "apple", 2, True)
    b, _ = goals.start("b", "soap", 1, False)
    assert a == (0, 1) and b == (2,)
    # Three trials of 0.65 s queued from an idle stream at time_scale 2, doubled, + margin.
    assert limit_s == pytest.approx(2 * 3 * goals.scheduler.trial_s / 2.0 + 30.0)
    _run_until_idle(goals)
    assert goals.wait("a", 0.0) == [TrialDone(0, 1, 2), TrialDone(1, 2, 2)]
    assert goals.wait("b", 0.0) == [TrialDone(2, 1, 1)]
    assert goals.wait("a", 0.0) == []
    assert goals.complete("a") and goals.complete("b")
    assert goals.finish("a") == (0, 1)
    assert goals.active == 1


def test_cancel_drops_only_the_goals_pending_trials(library):
    goals = _goals(library)
    goals.start("a", "apple", 3, True)
    goals.start("b", "soap", 2, True)
    while goals.wait("a", 0.0) == []:  # run until the first trial of a has ended
        goals.tick()
    assert goals.cancel("a") in ((1, 2), (2,))  # trial 1 may already be running
    ended = []
    for _ in range(3000):
        ended += [e.trial_id for e in goals.tick().events if e.phase == "end"]
    assert ended[-2:] == [3, 4]  # b's trials still run, in their place
    assert 2 not in ended
    assert goals.complete("b")


def test_bad_requests_and_too_many_goals_queue_nothing(library):
    goals = _goals(library)
    with pytest.raises(SimulatorError, match="unknown object 'banana'"):
        goals.start("x", "banana", 1, True)
    with pytest.raises(SimulatorError, match="n_trials"):
        goals.start("x", "apple", 0, True)
    for k in range(MAX_ACTIVE_GOALS):
        goals.start(k, "apple", 1, True)
    with pytest.raises(SimulatorError, match="explore goals are running"):
        goals.start("late", "apple", 1, True)
    with pytest.raises(SimulatorError, match="already running"):
        goals.start(0, "apple", 1, True)
    assert goals.pending_trials == MAX_ACTIVE_GOALS
    assert goals.finish(0) == ()  # a finished goal's queued trials are dropped
    assert goals.pending_trials == MAX_ACTIVE_GOALS - 1


def test_scheduler_cancel_keeps_other_trials_in_order(library):
    s = ExplorationScheduler(library, FAST)
    s.request("apple", 3)
    s.request("soap", 2)
    assert s.cancel([1, 3, 99]) == (1, 3)
    assert s.pending_trials == 3
    ends = [e.trial_id for _ in range(2000) for e in s.tick().events if e.phase == "end"]
    assert ends == [0, 2, 4]
