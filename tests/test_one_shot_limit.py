"""The one-shot limit measurement's bookkeeping (experiments/one_shot_limit.py)."""

import numpy as np

from experiments.one_shot_limit import _confusion, _nearest, _pairs


def test_confusion_rows_are_the_truth_and_pairs_rank_the_errors():
    labels = ["a", "b", "c"]
    conf = _confusion(["a", "b", "b", "c", "a"], ["a", "a", "a", "c", "b"], labels)
    assert conf.tolist() == [[1, 2, 0], [1, 0, 0], [0, 0, 1]]
    pairs = _pairs(conf, labels)
    assert [(p["true"], p["predicted"], p["count"]) for p in pairs] == [("a", "b", 2),
                                                                        ("b", "a", 1)]
    assert pairs[0]["share_of_errors"] == 2 / 3


def test_nearest_picks_the_closest_reference_row():
    ref = np.array([[0.0, 0.0], [10.0, 0.0]])
    assert _nearest(np.array([[1.0, 1.0], [9.0, -1.0]]), ref).tolist() == [0, 1]
