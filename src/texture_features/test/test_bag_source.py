"""Bag round trip through the typestore, messages and assembler; bag errors."""

import numpy as np
import pytest
from rosbags.rosbag2 import Writer
from tactile_common.typestore import BIOTAC_ALL, EXPLORATION_TRIAL, exploration_trial_message
from texture_features.assembler import AssemblerConfig, TrialAssembler
from texture_features.bag_source import read_bag_trials
from texture_features.descriptors import compute_descriptor
from texture_features.errors import SourceFormatError
from texture_features.events import PHASE_END, PHASE_START, StampedTrialEvent
from texture_features.messages import (
    event_from_exploration_trial,
    frame_from_biotac_all,
    trial_message_fields,
)

MS = 1_000_000
T0 = 1_700_000_000 * 1_000_000_000


def stream(rng, n=300, trials=((1, 20, 119, ("ff", "mf"), "cork"), (2, 150, 279, ("th",), ""))):
    """Bag items: frames every 10 ms (a few delivered out of order, some dropped) + events."""
    stamps = T0 + 10 * MS * np.arange(n, dtype=np.int64)
    frames = np.rint(rng.uniform(0, 400, size=(n, 5, 44))) + 2000
    keep = np.flatnonzero(rng.uniform(size=n) > 0.05)
    order = keep.copy()
    for i in range(0, order.size, 4):
        rng.shuffle(order[i : i + 4])
    items = [(stamps[i], stamps[i], frames[i]) for i in order]
    for tid, a, b, fingers, label in trials:
        for phase, k in ((PHASE_START, a), (PHASE_END, b)):
            event = StampedTrialEvent(tid, phase, int(stamps[k]), label, fingers)
            items.append((stamps[k] + 1, event))
    items.sort(key=lambda it: it[0])
    # log time = arrival order: frames keep their shuffled order via strictly rising log times
    return [(T0 + k * MS, *it[1:]) for k, it in enumerate(items)], stamps, frames, keep


def test_round_trip_equals_direct_window(tmp_path, write_bag, msg_dir):
    rng = np.random.default_rng(0)
    items, stamps, frames, keep = stream(rng)
    bag = write_bag(tmp_path / "bag", items)
    trials, stats = read_bag_trials(bag, msg_dir=msg_dir)
    assert [t.trial_id for t in trials] == [1, 2]
    for t, (a, b, cols) in zip(trials, ((20, 119, [0, 1]), (150, 279, [4])), strict=True):
        inside = keep[(keep >= a) & (keep <= b)]
        direct = frames[inside][:, cols]
        np.testing.assert_array_equal(t.window, direct)
        np.testing.assert_array_equal(t.stamps_ns, stamps[inside])
        assert t.missing_fraction == pytest.approx(1 - inside.size / (b - a + 1))
        np.testing.assert_allclose(t.descriptor(), compute_descriptor(direct), rtol=1e-9, atol=1e-9)
        assert t.source == str(bag)
    assert trials[0].label == "cork"
    assert trials[1].fingers == ("th",)
    assert stats.frames_received == keep.size


def test_live_path_on_same_messages_gives_same_descriptor(
        tmp_path, write_bag, store, msg_dir, frame_cdr):
    # what the node does: deserialise-free message objects through the same conversions
    rng = np.random.default_rng(1)
    items, *_ = stream(rng)
    bag_trials, _ = read_bag_trials(write_bag(tmp_path / "bag", items), msg_dir=msg_dir)
    asm = TrialAssembler()
    live = []
    for item in items:
        if isinstance(item[1], StampedTrialEvent):
            live += asm.add_event(
                event_from_exploration_trial(
                    exploration_trial_message(store, **trial_message_fields(item[1])))
            )
        else:
            live += asm.add_frame(
                *frame_from_biotac_all(
                    store.deserialize_cdr(frame_cdr(item[1], item[2]), BIOTAC_ALL))
            )
    live += asm.flush()
    assert len(live) == len(bag_trials) == 2
    for a, b in zip(live, bag_trials, strict=True):
        np.testing.assert_allclose(a.descriptor(), b.descriptor(), rtol=1e-9, atol=1e-9)


def test_grace_period_is_applied_like_live(tmp_path, write_bag, msg_dir):
    rng = np.random.default_rng(2)
    items, *_ = stream(rng)
    trials, _ = read_bag_trials(
        write_bag(tmp_path / "bag", items),
        msg_dir=msg_dir,
        assembler_config=AssemblerConfig(grace_s=0.2),
    )
    assert [t.trial_id for t in trials] == [1, 2]


def test_missing_topic_and_not_a_bag(tmp_path, write_bag, msg_dir):
    rng = np.random.default_rng(3)
    items, *_ = stream(rng, n=50, trials=((1, 5, 40, ("ff",), "x"),))
    bag = write_bag(tmp_path / "bag", items)
    with pytest.raises(SourceFormatError, match="no topic /other/trial in bag"):
        read_bag_trials(bag, msg_dir=msg_dir, trial_topic="/other/trial")
    with pytest.raises(SourceFormatError, match="has type tactile_interfaces/msg/ExplorationTrial"):
        read_bag_trials(bag, msg_dir=msg_dir, tactile_topic="/exploration/trial")
    (tmp_path / "empty").mkdir()
    with pytest.raises(SourceFormatError, match="not a readable rosbag2 bag"):
        read_bag_trials(tmp_path / "empty", msg_dir=msg_dir)
    with pytest.raises(SourceFormatError, match="no such bag"):
        read_bag_trials(tmp_path / "absent", msg_dir=msg_dir)


def test_no_trials_in_bag(tmp_path, write_bag, msg_dir):
    rng = np.random.default_rng(4)
    items, *_ = stream(rng, n=20, trials=())
    with pytest.raises(SourceFormatError, match="no complete trial"):
        read_bag_trials(write_bag(tmp_path / "bag", items), msg_dir=msg_dir)


def test_malformed_message_names_bag_topic_and_index(tmp_path, store, msg_dir, frame_cdr):
    good = store.deserialize_cdr(frame_cdr(T0, np.zeros((5, 44))), BIOTAC_ALL)
    bad = store.deserialize_cdr(frame_cdr(T0 + 10 * MS, np.zeros((5, 44))), BIOTAC_ALL)
    bad.tactiles[2].pac = np.zeros(21, dtype=np.int16)
    path = tmp_path / "bag"
    with Writer(path, version=9) as w:
        c = w.add_connection("/rh/tactile", BIOTAC_ALL, typestore=store)
        w.add_connection("/exploration/trial", EXPLORATION_TRIAL, typestore=store)
        w.write(c, 1, store.serialize_cdr(good, BIOTAC_ALL))
        w.write(c, 2, store.serialize_cdr(bad, BIOTAC_ALL))
    with pytest.raises(
        SourceFormatError,
        match=r"/rh/tactile message 1 .*finger rf: pac must have 22 samples, got 21",
    ):
        read_bag_trials(path, msg_dir=msg_dir)
