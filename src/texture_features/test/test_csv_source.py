"""CSV reader on the real samples and on malformed files (errors name file and line)."""

import numpy as np
import pytest
from texture_features.csv_source import CSV_HEADER, read_csv_trial
from texture_features.dataset import RealDataset
from texture_features.errors import SourceFormatError

HEADER = ",".join(CSV_HEADER)


def line(stamp="1581072654.214555703", value="1", n=44, trailing=True):
    return ",".join([stamp] + [value] * n) + ("," if trailing else "")


def test_real_samples_match_the_npz(csv_samples, real_dataset_path):
    ds = RealDataset.load(real_dataset_path)
    for path in csv_samples:
        trial = read_csv_trial(path)
        mat, num = (int(p) for p in path.stem[3:].split("_")[:2])
        assert trial.label == f"mat{mat}"
        assert trial.trial_id == num
        assert trial.fingers == ("ff",)
        i = int(np.flatnonzero((ds.material == mat) & (ds.trial == num))[0])
        ref = ds.window(i)
        np.testing.assert_array_equal(trial.window, ref.window)
        # npz stamps are float64 seconds (sub-microsecond rounding), CSV ones exact
        assert np.abs(trial.stamps_ns - ref.stamps_ns).max() < 1000
        assert trial.n_frames in (600, 800)


def test_first_sample_values_and_exact_stamp(csv_samples):
    trial = read_csv_trial(csv_samples[0])
    assert trial.stamps_ns[0] == 1581072654214555703
    np.testing.assert_array_equal(trial.window[0, 0, :4], [1, 87, 62, 483])


def test_line_without_trailing_comma_and_overrides(tmp_path):
    p = tmp_path / "x.csv"
    p.write_text(f"{HEADER}\n{line(trailing=False)}\n{line(value='2.5')}\n\n")
    trial = read_csv_trial(p, finger="mf", label="cork", trial_id=9)
    assert trial.window.shape == (2, 1, 44)
    assert trial.window[1, 0, 0] == 2.5
    assert (trial.label, trial.trial_id, trial.fingers) == ("cork", 9, ("mf",))


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", r"x\.csv:1: empty file"),
        (f"{HEADER}\n", r"x\.csv: no data lines"),
        ("timestamp,a,b\n1,2,3\n", r"x\.csv:1: unknown CSV layout"),
        (f"{HEADER}\n{line()}\n{line(n=43)}\n", r"x\.csv:3: expected 45 values .* got 44"),
        (f"{HEADER}\n{line(n=46)}\n", r"x\.csv:2: expected 45 values .* got 47"),
        (f"{HEADER}\n{line()}\n{line(value='abc')}\n", r"x\.csv:3: column tdc: not a number"),
        (f"{HEADER}\n{line(stamp='noon')}\n", r"x\.csv:2: column timestamp"),
        (f"{HEADER}\n{line(value='nan')}\n", r"x\.csv:2: column tdc: non-finite"),
    ],
)
def test_malformed_csv_names_file_and_line(tmp_path, text, message):
    p = tmp_path / "x.csv"
    p.write_text(text)
    with pytest.raises(SourceFormatError, match=message):
        read_csv_trial(p)


def test_missing_file_and_bad_finger(tmp_path):
    with pytest.raises(SourceFormatError, match="no such file"):
        read_csv_trial(tmp_path / "none.csv")
    p = tmp_path / "x.csv"
    p.write_text(f"{HEADER}\n{line()}\n")
    with pytest.raises(ValueError, match="unknown finger"):
        read_csv_trial(p, finger="toe")
