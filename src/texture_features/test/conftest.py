"""Shared fixtures: real-data locations (skip when absent) and a small bag writer."""

from pathlib import Path

import pytest
from rosbags.rosbag2 import Writer
from texture_features.dataset import default_dataset_path
from texture_features.events import StampedTrialEvent
from texture_features.typestore import (
    BIOTAC_ALL,
    EXPLORATION_TRIAL,
    biotac_all_message,
    exploration_trial_message,
    tactile_typestore,
)

MSG_DIR = Path(__file__).resolve().parents[2] / "tactile_interfaces" / "msg"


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
                    msg = exploration_trial_message(store, event)
                    writer.write(trial, log_ns, store.serialize_cdr(msg, EXPLORATION_TRIAL))
                else:
                    log_ns, stamp_ns, frame = item
                    msg = biotac_all_message(store, stamp_ns, frame)
                    writer.write(tact, log_ns, store.serialize_cdr(msg, BIOTAC_ALL))
        return path

    return write
