"""Shared fixtures: real-data locations (skip when absent) and a small bag writer."""

from pathlib import Path

import numpy as np
import pytest
from rosbags.rosbag2 import Writer
from tactile_common.messages import biotac_all_to_cdr
from tactile_common.typestore import (
    BIOTAC_ALL,
    EXPLORATION_TRIAL,
    exploration_trial_message,
    tactile_typestore,
)
from texture_features.dataset import default_dataset_path
from texture_features.events import StampedTrialEvent
from texture_features.messages import trial_message_fields

MSG_DIR = Path(__file__).resolve().parents[2] / "tactile_interfaces" / "msg"


def frame_cdr(stamp_ns, frame):
    """A BiotacAll's CDR bytes for a frame of (whole-number) counts."""
    return biotac_all_to_cdr(stamp_ns, np.rint(np.asarray(frame)).astype(np.int16), "rh_distal")


@pytest.fixture(name="frame_cdr")
def frame_cdr_fixture():
    """The frame encoder of the bags these tests write."""
    return frame_cdr


@pytest.fixture(scope="session")
def real_dataset_path():
    path = default_dataset_path()
    if path is None:
        pytest.skip("real dataset biotac_slide_20_50 not found (set BIOTAC_SLIDE_20_50)")
    return path


@pytest.fixture(scope="session")
def csv_samples(real_dataset_path):
    d = real_dataset_path.parent / "csv_samples"
    files = sorted(d.glob("mat*_bio.csv"))
    if len(files) < 2:
        pytest.skip(f"CSV samples not found in {d}")
    return files


@pytest.fixture(scope="session")
def msg_dir():
    if not MSG_DIR.is_dir():
        pytest.skip(f"tactile_interfaces msg directory {MSG_DIR} not found")
    return MSG_DIR


@pytest.fixture(scope="session")
def store(msg_dir):
    return tactile_typestore(msg_dir)


@pytest.fixture
def write_bag(store):
    """write_bag(path, items); items are (log_ns, stamp_ns, frame) or (log_ns, event)."""

    def write(path, items, tactile_topic="/rh/tactile", trial_topic="/exploration/trial"):
        with Writer(path, version=9) as writer:
            tact = writer.add_connection(tactile_topic, BIOTAC_ALL, typestore=store)
            trial = writer.add_connection(trial_topic, EXPLORATION_TRIAL, typestore=store)
            for item in items:
                if isinstance(item[1], StampedTrialEvent):
                    log_ns, event = item
                    msg = exploration_trial_message(store, **trial_message_fields(event))
                    writer.write(trial, log_ns, store.serialize_cdr(msg, EXPLORATION_TRIAL))
                else:
                    log_ns, stamp_ns, frame = item
                    writer.write(tact, log_ns, frame_cdr(stamp_ns, frame))
        return path

    return write
