"""Frame <-> message conversion, checked against the interface definitions."""

from __future__ import annotations

import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from tactile_common.errors import MessageLayoutError
from tactile_common.layout import ELECTRODES, N_ELECTRODES, N_PAC, PAC, PDC, TAC, TDC
from tactile_common.messages import biotac_all_to_frame, biotac_to_row

MSG_DIR = Path(__file__).resolve().parents[2] / "tactile_interfaces" / "msg"


def frame_to_biotac_fields(row):
    """Field values of one Biotac for a (44,) int16 row, set by hand: the reference the
    codec is checked against (pac0/pac1 are the first two PAC samples)."""
    pac = [int(v) for v in row[PAC]]
    return {"pac0": pac[0], "pac1": pac[1], "pac": pac, "pdc": int(row[PDC]),
            "tac": int(row[TAC]), "tdc": int(row[TDC]),
            "electrodes": [int(v) for v in row[ELECTRODES]]}


def frame_to_biotac_all_fields(frame):
    return [frame_to_biotac_fields(row) for row in frame]


def msg_fields(name: str) -> dict[str, str]:
    """Field name -> type of a .msg file (constants and comments skipped)."""
    fields = {}
    for line in (MSG_DIR / f"{name}.msg").read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line and "=" not in line:
            ftype, fname = line.split()[:2]
            fields[fname] = ftype
    return fields


@pytest.mark.skipif(not MSG_DIR.is_dir(), reason="tactile_interfaces/msg not in this checkout")
def test_fields_match_the_interface_definitions():
    biotac = msg_fields("Biotac")
    fields = frame_to_biotac_fields(np.arange(44, dtype=np.int16))
    assert set(fields) == set(biotac)
    for name, ftype in biotac.items():
        base = re.sub(r"\[.*\]", "", ftype)
        assert base == "int16"
        assert isinstance(fields[name], list) == ftype.endswith("[]")
    tactiles = msg_fields("BiotacAll")["tactiles"]
    assert tactiles == "Biotac[5]"


def test_round_trip_through_duck_typed_messages():
    rng = np.random.default_rng(0)
    for frame in rng.integers(0, 4096, (6, 5, 44)).astype(np.int16):
        fields = frame_to_biotac_all_fields(frame)
        msg = SimpleNamespace(tactiles=[SimpleNamespace(**f) for f in fields])
        np.testing.assert_array_equal(biotac_all_to_frame(msg), frame)
        # rosbags deserialises int16[] as numpy arrays; rclpy uses array.array
        as_arrays = SimpleNamespace(
            tactiles=[
                SimpleNamespace(**{k: np.asarray(v, dtype=np.int16) for k, v in f.items()})
                for f in fields
            ]
        )
        np.testing.assert_array_equal(biotac_all_to_frame(as_arrays), frame)


def test_field_values_follow_the_column_layout():
    row = np.arange(100, 144, dtype=np.int16)
    fields = frame_to_biotac_fields(row)
    assert fields["pac"] == list(row[PAC])
    assert len(fields["pac"]) == N_PAC
    assert (fields["pac0"], fields["pac1"]) == (int(row[PAC][0]), int(row[PAC][1]))
    assert fields["electrodes"] == list(row[ELECTRODES])
    assert len(fields["electrodes"]) == N_ELECTRODES
    assert (fields["tdc"], fields["tac"], fields["pdc"]) == (row[TDC], row[TAC], row[PDC])
    assert all(type(v) is int for v in fields["pac"])


def test_layout_errors_are_clear():
    good = frame_to_biotac_fields(np.zeros(44, dtype=np.int16))
    with pytest.raises(MessageLayoutError, match="whole numbers"):
        biotac_to_row(SimpleNamespace(**(good | {"pac": [0.5] * 22})))
    with pytest.raises(MessageLayoutError, match="int16 range"):
        biotac_to_row(SimpleNamespace(**(good | {"electrodes": [70000] * 19})))
    with pytest.raises(MessageLayoutError, match="numeric"):
        biotac_to_row(SimpleNamespace(**(good | {"pac": ["a"] * 22})))
    with pytest.raises(MessageLayoutError, match="22 samples"):
        biotac_to_row(SimpleNamespace(**(good | {"pac": [0] * 21})))
    with pytest.raises(MessageLayoutError, match="19 values"):
        biotac_to_row(SimpleNamespace(**(good | {"electrodes": [0] * 24})))
    with pytest.raises(MessageLayoutError, match="not a Biotac"):
        biotac_to_row(SimpleNamespace(pac=[0] * 22))
    with pytest.raises(MessageLayoutError, match="5 tactiles"):
        biotac_all_to_frame(SimpleNamespace(tactiles=[SimpleNamespace(**good)] * 4))
    with pytest.raises(MessageLayoutError, match="no 'tactiles'"):
        biotac_all_to_frame(object())


def test_cdr_bytes_are_the_serialized_message_both_ways():
    """The simulator publishes and the feature node reads BiotacAll as CDR bytes: they must
    be what rclpy serialises (the padding bytes it leaves unset aside) and read back."""
    pytest.importorskip("rclpy")
    msgs = pytest.importorskip("tactile_interfaces.msg")
    from rclpy.serialization import deserialize_message, serialize_message
    from tactile_common.messages import biotac_all_from_cdr, biotac_all_to_cdr

    rng = np.random.default_rng(1)
    for frame_id in ("rh_distal", "", "a_longer_frame_name"):
        frame = rng.integers(-32768, 32768, (5, 44)).astype(np.int16)
        stamp_ns = 1_797_539_731_123_456_789
        msg = msgs.BiotacAll()
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
        msg.header.frame_id = frame_id
        for tactile, fields in zip(msg.tactiles, frame_to_biotac_all_fields(frame), strict=True):
            for name, value in fields.items():
                setattr(tactile, name, value)
        data = biotac_all_to_cdr(stamp_ns, frame, frame_id)
        assert deserialize_message(data, msgs.BiotacAll) == msg
        reference = serialize_message(msg)
        assert len(data) == len(reference)
        for payload in (reference, reference + b"\0" * (-len(reference) % 4)):  # DDS pads
            stamp, read = biotac_all_from_cdr(payload)
            assert stamp == stamp_ns
            np.testing.assert_array_equal(read, frame)


def test_cdr_reader_declines_what_it_does_not_know():
    from tactile_common.messages import biotac_all_from_cdr, biotac_all_to_cdr

    data = biotac_all_to_cdr(0, np.zeros((5, 44), dtype=np.int16), "rh_distal")
    assert biotac_all_from_cdr(data) is not None
    assert biotac_all_from_cdr(b"\x00\x00" + data[2:]) is None  # big-endian encapsulation
    assert biotac_all_from_cdr(data[:-2]) is None
    assert biotac_all_from_cdr(data[:10]) is None
    bad = bytearray(data)
    bad[32] = 21  # the first PAC sequence length (22 -> 21)
    assert biotac_all_from_cdr(bytes(bad)) is None
    with pytest.raises(MessageLayoutError, match="int16"):
        biotac_all_to_cdr(0, np.zeros((5, 44)), "rh_distal")
