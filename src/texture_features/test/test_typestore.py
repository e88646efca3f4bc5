"""Typestore construction from the .msg texts and message helpers."""

import numpy as np
import pytest
from texture_features.errors import SourceFormatError
from texture_features.events import PHASE_START, StampedTrialEvent
from texture_features.messages import event_from_exploration_trial, frame_from_biotac_all
from texture_features.typestore import (
    BIOTAC_ALL,
    EXPLORATION_TRIAL,
    TEXTURE_DESCRIPTOR,
    biotac_all_message,
    exploration_trial_message,
    find_msg_dir,
    tactile_typestore,
)


def test_store_has_project_types(store):
    for name in (BIOTAC_ALL, EXPLORATION_TRIAL, TEXTURE_DESCRIPTOR):
        assert name in store.types
    assert "std_msgs/msg/Header" in store.types


def test_default_lookup_finds_source_tree(msg_dir):
    # without ament (or with it), some msg directory holding BiotacAll.msg is found
    assert (find_msg_dir() / "BiotacAll.msg").is_file()
    assert BIOTAC_ALL in tactile_typestore().types


def test_bad_msg_dir(tmp_path):
    with pytest.raises(SourceFormatError, match=r"not a directory with \.msg files"):
        tactile_typestore(tmp_path)


def test_frame_and_event_round_trip_through_cdr(store):
    rng = np.random.default_rng(0)
    frame = np.rint(rng.uniform(0, 4095, size=(5, 44)))
    stamp = 1_700_000_000_123_456_789
    raw = store.serialize_cdr(biotac_all_message(store, stamp, frame), BIOTAC_ALL)
    got_stamp, got = frame_from_biotac_all(store.deserialize_cdr(raw, BIOTAC_ALL))
    assert got_stamp == stamp
    np.testing.assert_array_equal(got, frame)
    ev = StampedTrialEvent(7, PHASE_START, stamp, "cork", ("rf", "ff"))
    raw = store.serialize_cdr(exploration_trial_message(store, ev, ("mf",)), EXPLORATION_TRIAL)
    assert event_from_exploration_trial(store.deserialize_cdr(raw, EXPLORATION_TRIAL)) == ev


def test_message_helpers_validate(store):
    with pytest.raises(SourceFormatError, match=r"frame must be \(5, 44\)"):
        biotac_all_message(store, 0, np.zeros((4, 44)))
    msg = biotac_all_message(store, 0, np.zeros((5, 44)))
    msg.tactiles[0].electrodes = np.zeros(24, dtype=np.int16)
    with pytest.raises(SourceFormatError, match="finger ff: electrodes must have 19 values"):
        frame_from_biotac_all(msg)
    msg.tactiles = msg.tactiles[:4]
    with pytest.raises(SourceFormatError, match="expected 5 tactiles"):
        frame_from_biotac_all(msg)
