"""The exploration stream: event/tick consistency, request validation, resting levels."""

from __future__ import annotations

import numpy as np
import pytest
from biotac_driver_sim.errors import ConfigError, UnknownObjectError
from biotac_driver_sim.kinematics import JOINT_LOWER, JOINT_UPPER, rest_posture
from biotac_driver_sim.sensor import HandSensors
from biotac_driver_sim.stream import REMEMBERED_REQUESTS, ExplorationScheduler
from sklearn.discriminant_analysis import LinearDiscriminantAnalysis
from sklearn.ensemble import RandomForestClassifier
from sklearn.linear_model import LogisticRegression
from sklearn.model_selection import StratifiedKFold, cross_val_score
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from tactile_common.layout import ELECTRODES, FINGERS, PAC

from biotac_driver_sim.config import SynthesisConfig

FAST = SynthesisConfig(sliding_duration_s=0.5)


def run(scheduler: ExplorationScheduler, n: int):
    return [scheduler.tick() for _ in range(n)]


def test_events_bracket_each_sliding_window(library):
    s = ExplorationScheduler(library, FAST, seed=3, rest_s=0.2, approach_s=0.1, release_s=0.1)
    assert s.request("apple", 2) == (0, 1)
    assert s.request("soap", 1, publish_label=False) == (2,)
    ticks = run(s, 400)
    assert [t.index for t in ticks] == list(range(400))
    assert ticks[1].time_s == pytest.approx(0.01)
    events = [(t.index, e) for t in ticks for e in t.events]
    assert [(e.trial_id, e.phase) for _, e in events] == [
        (0, "start"), (0, "end"), (1, "start"), (1, "end"), (2, "start"), (2, "end")
    ]
    assert [e.object_name for _, e in events] == ["apple"] * 4 + ["", ""]
    for (i_start, start), (i_end, end) in zip(events[::2], events[1::2], strict=True):
        assert i_end - i_start + 1 == FAST.n_frames
        assert start.sliding_fingers == end.sliding_fingers
        assert len(start.sliding_fingers) == 2
        assert len(start.holding_fingers) == 3
        window = ticks[i_start : i_end + 1]
        assert all(t.phase == "slide" and t.trial_id == start.trial_id for t in window)
        assert ticks[i_start - 1].phase == "approach"
        assert ticks[i_end + 1].phase == "release"
    assert ticks[-1].phase == "idle"
    assert s.pending_trials == 0
    for t in ticks:
        assert t.frame.shape == (5, 44)
        assert t.frame.dtype == np.int16
        assert t.joint_positions.shape == (24,)
        assert np.all(t.joint_positions >= JOINT_LOWER)
        assert np.all(t.joint_positions <= JOINT_UPPER)


def test_fingers_lift_between_trials_and_close_for_each(library):
    s = ExplorationScheduler(library, FAST, seed=1, rest_s=0.3, approach_s=0.2, release_s=0.2)
    s.request("rough ball", 2)
    ticks = run(s, 260)
    hand = HandSensors.from_seed(FAST.hand_seed)
    rest = [t for t in ticks if t.phase == "rest"]
    slide = [t for t in ticks if t.phase == "slide"]
    rest_drop = np.mean([hand.resting[:, ELECTRODES] - t.frame[:, ELECTRODES] for t in rest])
    slide_drop = np.mean([hand.resting[:, ELECTRODES] - t.frame[:, ELECTRODES] for t in slide])
    assert abs(rest_drop) < 15 < slide_drop
    q_rest = rest_posture()
    assert np.abs(rest[0].joint_positions - q_rest).max() < 0.02
    flexion = np.mean([t.joint_positions - q_rest for t in slide], axis=0)
    assert flexion.max() > 0.3
    starts = [e for t in slide for e in t.events if e.phase == "start"]
    for event in starts:
        sliding = [FINGERS.index(f) for f in event.sliding_fingers]
        window = [t for t in slide if t.trial_id == event.trial_id]
        pac_std = np.array([t.frame[:, PAC] for t in window]).std(axis=(0, 2))
        assert pac_std[sliding].min() > pac_std[[i for i in range(5) if i not in sliding]].max()


def test_idle_stream_rests_with_noise(library):
    s = ExplorationScheduler(library, FAST, seed=0)
    ticks = run(s, 50)
    assert {t.phase for t in ticks} == {"idle"}
    frames = np.array([t.frame for t in ticks]).astype(float)
    assert 0 < frames[:, :, PAC].std() < 10
    assert not any(t.events for t in ticks)


def test_bad_requests_raise_and_change_nothing(library):
    s = ExplorationScheduler(library, FAST, seed=0)
    s.request("orange", 1)
    for args, error in [
        (("banana", 1), UnknownObjectError),
        (("orange", 0), ValueError),
        (("orange", -3), ValueError),
        (("orange", 2.5), ValueError),
        (("orange", True), ValueError),
        (("orange", 10**6), ValueError),
        ((None, 1), ValueError),
    ]:
        with pytest.raises(error):
            s.request(*args)
    assert s.pending_trials == 1
    assert s.request("orange", 1) == (1,)
    with pytest.raises(ConfigError, match="seed"):
        ExplorationScheduler(library, FAST, seed=-1)
    with pytest.raises(ConfigError, match="rest_s"):
        ExplorationScheduler(library, FAST, rest_s=0.0)


def test_a_repeated_request_id_answers_the_same_trials_without_queuing_again(library):
    """A client retrying after a lost reply must not queue the explorations twice."""
    s = ExplorationScheduler(library, FAST, seed=0)
    first = s.submit("apple", 3, True, request_id="req-1")
    assert first.trial_ids == (0, 1, 2) and not first.repeat
    again = s.submit("apple", 3, True, request_id="req-1")
    assert again.trial_ids == (0, 1, 2) and again.repeat
    assert s.pending_trials == 3
    assert s.request("apple", 3, True, request_id="req-2") == (3, 4, 5)
    assert s.request("apple", 1) == (6,) and s.request("apple", 1) == (7,)  # no id: no dedup
    assert s.request("apple", 3, True, request_id="req-1") == (0, 1, 2)  # still remembered
    assert s.pending_trials == 8


def test_a_request_id_reused_with_other_arguments_is_refused_and_changes_nothing(library):
    s = ExplorationScheduler(library, FAST, seed=0)
    s.request("apple", 2, True, request_id="x")
    for args in [("soap", 2, True), ("apple", 3, True), ("apple", 2, False)]:
        with pytest.raises(ValueError, match="request_id 'x' was already used for 2 trial"):
            s.request(*args, request_id="x")
    with pytest.raises(ValueError, match="request_id"):
        s.request("apple", 1, True, request_id="y" * 1000)
    with pytest.raises(ValueError, match="request_id"):
        s.request("apple", 1, True, request_id=7)  # type: ignore[arg-type]
    assert s.pending_trials == 2
    # A refused request is not remembered: the id still means "2 of apple".
    with pytest.raises(UnknownObjectError):
        s.request("banana", 1, request_id="z")
    assert s.request("apple", 1, request_id="z") == (2,)


def test_request_ids_are_remembered_for_the_last_requests_only(library):
    s = ExplorationScheduler(library, FAST, seed=0)
    s.request("apple", 1, request_id="oldest")
    s.request("apple", 1, request_id="kept")
    for i in range(REMEMBERED_REQUESTS - 1):
        s.request("apple", 1, request_id=f"r{i}")
        if i == 0:
            s.request("apple", 1, request_id="kept")  # a repeat counts as recent use
    # "oldest" was pushed out by the newer ids and is a new request again.
    assert s.request("apple", 1, request_id="oldest") == (REMEMBERED_REQUESTS + 1,)
    assert s.request("apple", 1, request_id="kept") == (1,)


def test_stream_is_deterministic_from_seed(library):
    def frames(seed):
        s = ExplorationScheduler(library, FAST, seed=seed, rest_s=0.1)
        s.request("string ball", 1)
        return np.array([t.frame for t in run(s, 120)])

    np.testing.assert_array_equal(frames(5), frames(5))
    assert not np.array_equal(frames(5), frames(6))


def channel_means(frames: np.ndarray) -> np.ndarray:
    """Mean level of every channel of every finger: tdc, tac, pdc, PAC, 19 electrodes."""
    mean = frames.astype(float).mean(axis=0)
    pac = mean[:, PAC].mean(axis=1, keepdims=True)
    return np.concatenate([mean[:, :3], pac, mean[:, ELECTRODES]], axis=1).ravel()


def test_resting_levels_do_not_reveal_the_object(library):
    """A fair adversary: per-trial means of every channel of all five fingers over the
    resting window before each trial, with three classifiers; must stay near chance."""
    names = library.names()
    per_object = 12
    config = SynthesisConfig(sliding_duration_s=0.2)
    s = ExplorationScheduler(library, config, seed=11, rest_s=0.3, approach_s=0.05,
                             release_s=0.05)
    order = np.random.default_rng(0).permutation(np.repeat(np.arange(len(names)), per_object))
    for k in order:
        s.request(names[k], 1)
    features: dict[int, list[np.ndarray]] = {}
    labels: dict[int, int] = {}
    trial_of_request = dict(enumerate(order))
    while s.pending_trials or len(labels) < len(order):
        tick = s.tick()
        if tick.phase == "rest":
            features.setdefault(tick.trial_id, []).append(tick.frame)
        for event in tick.events:
            labels[event.trial_id] = int(trial_of_request[event.trial_id])
    x = np.array([channel_means(np.array(features[i])) for i in sorted(labels)])
    y = np.array([labels[i] for i in sorted(labels)])
    assert x.shape == (len(order), 5 * 23)
    chance = 1.0 / len(names)
    cv = StratifiedKFold(4, shuffle=True, random_state=0)
    for clf in (
        LinearDiscriminantAnalysis(solver="lsqr", shrinkage="auto"),
        make_pipeline(StandardScaler(), LogisticRegression(C=0.1, max_iter=300)),
        RandomForestClassifier(60, random_state=0),
    ):
        accuracy = cross_val_score(clf, x, y, cv=cv).mean()
        assert accuracy <= 2.0 * chance, type(clf).__name__
