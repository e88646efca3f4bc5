"""The default descriptor separates the 20 real materials (quick fixed-parameter check).

The full nested-CV figure and the ablation are produced by
``python -m experiments.evaluate_real`` (docs/features.md); this test
keeps the default set honest with one fast 5-fold run.
"""

import numpy as np
import pytest
from sklearn.model_selection import StratifiedKFold, cross_val_score
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC
from texture_features.dataset import RealDataset, default_dataset_path
from texture_features.descriptors import DEFAULT_CONFIG, PAPER_BLOCKS, DescriptorConfig

from experiments.evaluate_real import ablation_sets, columns_for, descriptor_matrix

DATASET = default_dataset_path()


@pytest.mark.skipif(DATASET is None, reason="real dataset biotac_slide_20_50 not found "
                    "(set BIOTAC_SLIDE_20_50)")
def test_default_descriptor_cv_accuracy_on_real_data():
    real_dataset_path = DATASET
    ds = RealDataset.load(real_dataset_path)
    x, ext = descriptor_matrix(ds, DEFAULT_CONFIG)
    assert np.isfinite(x).all()
    y = ds.material
    model = make_pipeline(StandardScaler(), SVC(C=100.0, gamma=1.0 / x.shape[1]))
    cv = StratifiedKFold(5, shuffle=True, random_state=0)
    acc = cross_val_score(model, x, y, cv=cv).mean()
    assert acc >= 0.95
    # the paper's blocks alone are clearly weaker: the extra blocks earn their place
    paper = x[:, columns_for(ext, [b for b in PAPER_BLOCKS if b in DEFAULT_CONFIG.blocks])]
    paper_model = make_pipeline(StandardScaler(), SVC(C=100.0, gamma=1.0 / paper.shape[1]))
    assert cross_val_score(paper_model, paper, y, cv=cv).mean() < acc - 0.02


def test_ablation_sets_cover_every_block():
    sets = dict(ablation_sets(DEFAULT_CONFIG.blocks))
    assert sets["default"] == DEFAULT_CONFIG.blocks
    for b in DEFAULT_CONFIG.blocks:
        assert b not in sets[f"default - {b}"]
    assert all(DescriptorConfig(blocks=bs) for bs in sets.values())


def test_evaluate_main_reports_missing_dataset(tmp_path, capsys):
    from experiments.evaluate_real import main

    assert main(["--dataset", str(tmp_path / "absent.npz"), "--no-ablation"]) == 1
    assert "no such file" in capsys.readouterr().err
