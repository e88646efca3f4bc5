"""A real recording converted by recording_to_bag gives, through texture_features' bag
reader (the live node's decoder and assembler), the descriptors the offline library computes
from the npz for the same trials."""

from __future__ import annotations

import numpy as np
import pytest
from tactile_bags.recording_to_bag import main as recording_to_bag
from texture_features.bag_source import read_bag_trials
from texture_features.csv_source import read_csv_trial
from texture_features.dataset import RealDataset, default_dataset_path

DATASET = default_dataset_path()
pytestmark = pytest.mark.skipif(
    DATASET is None, reason="real dataset biotac_slide_20_50 not found (set BIOTAC_SLIDE_20_50)")


@pytest.fixture(scope="module")
def dataset() -> RealDataset:
    assert DATASET is not None
    return RealDataset.load(DATASET)


def test_npz_trials_through_the_bag_reader_keep_their_descriptors(dataset, tmp_path):
    bag, finger = tmp_path / "real.bag", "lf"
    argv = [str(DATASET), "-o", str(bag), "--finger", finger,
            "--materials", "4,12,20", "--trials", "7,50"]
    assert recording_to_bag(argv) == 0
    trials, stats = read_bag_trials(bag)
    expected = np.flatnonzero(np.isin(dataset.material, [4, 12, 20])
                              & np.isin(dataset.trial, [7, 50]))
    assert [t.trial_id for t in trials] == expected.tolist()
    assert stats.duplicate_frames == stats.late_frames_dropped == stats.unmatched_ends == 0
    for trial in trials:
        offline = dataset.window(trial.trial_id)
        assert trial.fingers == (finger,)
        assert trial.label == offline.label
        np.testing.assert_array_equal(trial.window, offline.window)
        diff = np.abs(trial.descriptor() - offline.descriptor()).max()
        assert diff <= 1e-9, f"trial {trial.trial_id}: live descriptor differs by {diff}"


def test_csv_samples_through_the_bag_reader_keep_their_descriptors(dataset, tmp_path):
    assert DATASET is not None
    samples = sorted((DATASET.parent / "csv_samples").glob("mat*_bio.csv"))
    if len(samples) < 2:
        pytest.skip(f"CSV samples not found in {DATASET.parent / 'csv_samples'}")
    bag = tmp_path / "csv.bag"
    assert recording_to_bag([*map(str, samples), "-o", str(bag), "--finger", "rf",
                             "--clock", "--no-labels"]) == 0
    trials, _ = read_bag_trials(bag)
    assert len(trials) == len(samples)
    for trial, path in zip(trials, samples, strict=True):
        offline = read_csv_trial(path)
        assert trial.label == ""
        np.testing.assert_array_equal(trial.window, offline.window)
        assert np.abs(trial.descriptor() - offline.descriptor()).max() <= 1e-9

