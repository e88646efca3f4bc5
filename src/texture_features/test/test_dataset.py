"""npz dataset reader: the real file (when present) and validation on small fakes."""

import numpy as np
import pytest
from tactile_common.layout import COLUMNS
from texture_features.dataset import RealDataset, default_dataset_path
from texture_features.errors import SourceFormatError


def fake_arrays(n_trials=3, frames_per_trial=5):
    n = n_trials * frames_per_trial
    rng = np.random.default_rng(0)
    return {
        "frames": rng.integers(0, 100, size=(n, 44)).astype(np.int16),
        "timestamp": 1.5e9 + 0.01 * np.arange(n),
        "offsets": np.arange(0, n + 1, frames_per_trial, dtype=np.int64),
        "material": np.array([1, 2, 2][:n_trials], dtype=np.int16),
        "trial": np.array([1, 1, 2][:n_trials], dtype=np.int16),
        "columns": np.array(COLUMNS),
        "material_names": np.array(["Cork", "Felt"]),
    }


def save(tmp_path, arrays):
    p = tmp_path / "d.npz"
    np.savez(p, **arrays)
    return p


def test_fake_dataset_windows(tmp_path):
    a = fake_arrays()
    ds = RealDataset.load(save(tmp_path, a), finger="rf")
    assert len(ds) == 3
    assert ds.labels == ("Cork", "Felt", "Felt")
    w = ds.window(2)
    assert w.window.shape == (5, 1, 44)
    np.testing.assert_array_equal(w.window[:, 0], a["frames"][10:15])
    assert (w.trial_id, w.label, w.fingers) == (2, "Felt", ("rf",))
    assert [t.trial_id for t in ds] == [0, 1, 2]
    with pytest.raises(IndexError):
        ds.window(3)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda a: a.pop("offsets"), "missing key.*offsets"),
        (lambda a: a.update(columns=np.array(COLUMNS[::-1])), "unknown column layout"),
        (lambda a: a.update(frames=a["frames"][:, :40]), r"frames must be \(N, 44\)"),
        (lambda a: a.update(offsets=np.array([0, 5, 3, 15])), "offsets must rise"),
        (lambda a: a.update(material=np.array([1, 2, 3])), "trial 2 has material 3"),
        (lambda a: a.update(timestamp=a["timestamp"][:-1]), "timestamp must be"),
        (lambda a: a.update(trial=np.array([1, 2])), "one per trial"),
    ],
)
def test_invalid_dataset_raises(tmp_path, change, message):
    a = fake_arrays()
    change(a)
    with pytest.raises(SourceFormatError, match=message):
        RealDataset.load(save(tmp_path, a))


def test_empty_trial_names_trial(tmp_path):
    a = fake_arrays()
    a["offsets"] = np.array([0, 5, 5, 15])
    ds = RealDataset.load(save(tmp_path, a))
    with pytest.raises(SourceFormatError, match=r"trial 1 .* has no frames"):
        ds.window(1)


def test_not_an_npz_and_object_arrays(tmp_path):
    bad = tmp_path / "bad.npz"
    bad.write_text("hello")
    with pytest.raises(SourceFormatError, match="not a readable npz"):
        RealDataset.load(bad)
    a = fake_arrays()
    a["material_names"] = np.array(["Cork", None], dtype=object)
    with pytest.raises(SourceFormatError, match="not a readable npz"):
        RealDataset.load(save(tmp_path, a))
    with pytest.raises(SourceFormatError, match="no such file"):
        RealDataset.load(tmp_path / "absent.npz")


def test_env_var_points_at_dataset(tmp_path, monkeypatch):
    p = save(tmp_path, fake_arrays())
    monkeypatch.setenv("BIOTAC_SLIDE_20_50", str(p))
    assert default_dataset_path() == p
    monkeypatch.setenv("BIOTAC_SLIDE_20_50", str(tmp_path / "missing.npz"))
    assert default_dataset_path() is None


def test_real_dataset_shape(real_dataset_path):
    ds = RealDataset.load(real_dataset_path)
    assert len(ds) == 1000
    assert len(set(ds.labels)) == 20
    w = ds.window(999)
    assert w.label == "Metal"
    assert w.n_frames in (599, 600, 799, 800, 801)
