"""The raw recording readers: what texture_features' tests do not cover (int16 counts, line
numbers, per-trial frames of the npz, stamp order)."""

import numpy as np
import pytest
from tactile_common.layout import COLUMNS
from tactile_common.recordings import (
    CSV_HEADER,
    NpzRecording,
    RecordingError,
    first_non_increasing,
    read_csv_recording,
)


def _line(stamp: str, value: str = "3") -> str:
    return ",".join([stamp] + [value] * len(COLUMNS)) + ","


def test_csv_rows_keep_their_line_numbers_and_name(tmp_path):
    p = tmp_path / "mat7_12_bio.csv"
    p.write_text("\n".join([",".join(CSV_HEADER), _line("1.5"), "", _line("1.51", "-4")]) + "\n")
    rec = read_csv_recording(p)
    assert (rec.label, rec.trial) == ("mat7", 12)
    assert rec.line_numbers.tolist() == [2, 4]
    assert rec.stamps_ns.tolist() == [1_500_000_000, 1_510_000_000]
    frames = rec.int16_frames()
    assert frames.dtype == np.int16
    assert frames[1].tolist() == [-4] * len(COLUMNS)


@pytest.mark.parametrize("value", ["2.5", "40000", "-32769"])
def test_int16_frames_refuse_fractions_and_overflow_naming_line_and_column(tmp_path, value):
    p = tmp_path / "x.csv"
    fields = ["1.0"] + ["1"] * len(COLUMNS)
    fields[3] = value  # pdc
    p.write_text(",".join(CSV_HEADER) + "\n" + _line("0.99") + "\n" + ",".join(fields) + "\n")
    rec = read_csv_recording(p)
    assert (rec.label, rec.trial) == ("x", 0)
    with pytest.raises(RecordingError, match=r"x\.csv:3: column pdc: .* not a whole number"):
        rec.int16_frames()


def test_npz_trial_frames_and_empty_trial(tmp_path):
    n = 6
    p = tmp_path / "d.npz"
    frames = np.arange(n * 44, dtype=np.int16).reshape(n, 44)
    np.savez(p, frames=frames, timestamp=2.0 + 0.015625 * np.arange(n),  # exact in float64
             offsets=np.array([0, 4, 4, 6]), material=np.array([1, 2, 1]),
             trial=np.array([1, 1, 2]), columns=np.array(COLUMNS),
             material_names=np.array(["Cork", "Felt"]))
    rec = NpzRecording.load(p)
    assert rec.labels == ("Cork", "Felt", "Cork")
    rows, stamps = rec.trial_frames(2)
    np.testing.assert_array_equal(rows, frames[4:6])
    assert stamps.tolist() == [2_062_500_000, 2_078_125_000]
    with pytest.raises(RecordingError, match=r"trial 1 \(material 2, trial 1\) has no frames"):
        rec.trial_frames(1)
    with pytest.raises(IndexError):
        rec.trial_frames(3)


def test_first_non_increasing():
    assert first_non_increasing(np.array([1, 2, 3])) is None
    assert first_non_increasing(np.array([5])) is None
    assert first_non_increasing(np.array([1, 3, 3, 2])) == 2
    assert first_non_increasing(np.array([4, 1])) == 1
