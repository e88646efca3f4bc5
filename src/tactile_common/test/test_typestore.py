"""Typestore construction from the .msg texts."""

import numpy as np
import pytest
from tactile_common.errors import MessageTypesError
from tactile_common.messages import biotac_all_to_cdr, biotac_all_to_frame
from tactile_common.typestore import (
    BIOTAC_ALL,
    EXPLORATION_TRIAL,
    TEXTURE_DESCRIPTOR,
    find_msg_dir,
    tactile_typestore,
)


def test_store_has_project_types(store):
    for name in (BIOTAC_ALL, EXPLORATION_TRIAL, TEXTURE_DESCRIPTOR):
        assert name in store.types
    assert "std_msgs/msg/Header" in store.types


def test_default_lookup_finds_source_tree(store):
    # without ament (or with it), some msg directory holding BiotacAll.msg is found
    assert (find_msg_dir() / "BiotacAll.msg").is_file()
    assert BIOTAC_ALL in tactile_typestore().types


def test_bad_msg_dir(tmp_path):
    with pytest.raises(MessageTypesError, match=r"not a directory with \.msg files"):
        tactile_typestore(tmp_path)


def test_encoded_frame_is_the_bag_readers_message(store):
    """The codec's bytes are what rosbags deserialises as a BiotacAll, header and all."""
    frame = np.random.default_rng(0).integers(0, 4096, (5, 44)).astype(np.int16)
    stamp = 1_700_000_000_123_456_789
    msg = store.deserialize_cdr(biotac_all_to_cdr(stamp, frame, "rh_distal"), BIOTAC_ALL)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == divmod(stamp, 1_000_000_000)
    assert msg.header.frame_id == "rh_distal"
    np.testing.assert_array_equal(biotac_all_to_frame(msg), frame)
    assert [t.pac0 for t in msg.tactiles] == list(frame[:, 3])
