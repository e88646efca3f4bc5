"""Received messages as texture_features' frames and events, through the typestore."""

import numpy as np
import pytest
from tactile_common.messages import biotac_all_to_cdr
from tactile_common.typestore import BIOTAC_ALL, EXPLORATION_TRIAL, exploration_trial_message
from texture_features.errors import SourceFormatError
from texture_features.events import PHASE_START, StampedTrialEvent
from texture_features.messages import (
    event_from_exploration_trial,
    frame_from_biotac_all,
    trial_message_fields,
)


def test_frame_and_event_round_trip_through_cdr(store):
    rng = np.random.default_rng(0)
    frame = np.rint(rng.uniform(0, 4095, size=(5, 44)))
    stamp = 1_700_000_000_123_456_789
    raw = biotac_all_to_cdr(stamp, frame.astype(np.int16), "rh_distal")
    got_stamp, got = frame_from_biotac_all(store.deserialize_cdr(raw, BIOTAC_ALL))
    assert got_stamp == stamp
    np.testing.assert_array_equal(got, frame)
    ev = StampedTrialEvent(7, PHASE_START, stamp, "cork", ("rf", "ff"))
    msg = exploration_trial_message(store, **trial_message_fields(ev), holding_fingers=("mf",))
    raw = store.serialize_cdr(msg, EXPLORATION_TRIAL)
    assert event_from_exploration_trial(store.deserialize_cdr(raw, EXPLORATION_TRIAL)) == ev


def test_malformed_frames_are_refused(store):
    raw = biotac_all_to_cdr(0, np.zeros((5, 44), dtype=np.int16), "rh_distal")
    msg = store.deserialize_cdr(raw, BIOTAC_ALL)
    msg.tactiles[0].electrodes = np.zeros(24, dtype=np.int16)
    with pytest.raises(SourceFormatError, match="finger ff: electrodes must have 19 values"):
        frame_from_biotac_all(msg)
    msg.tactiles = msg.tactiles[:4]
    with pytest.raises(SourceFormatError, match="expected 5 tactiles"):
        frame_from_biotac_all(msg)
