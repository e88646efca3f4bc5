"""The unknown score: the top class score, low for a descriptor no taught class claims."""

import numpy as np
from transfer_learner.hybrid import HybridLearner
from transfer_learner.lssvm import LSSVMGridSearch
from transfer_learner.novelty import DEFAULT_UNKNOWN_THRESHOLD, unknown_score
from transfer_learner.priors import PriorBank
from transfer_learner.settings import LearnerConfig


def test_score_is_the_top_class_score_of_each_row():
    scores = np.array([[0.2, -0.9, 0.7], [-0.8, -0.6, -0.95]])
    assert np.array_equal(unknown_score(scores), [0.7, -0.6])
    assert unknown_score(scores[1]) == -0.6


def test_far_descriptor_is_unknown_and_a_taught_one_is_not(blobs):
    rng = np.random.default_rng(3)
    centres = rng.normal(size=(8, 5)) * 4.0
    Xp, yp = blobs(centres[:4], 20, rng, prefix="p")
    priors = LSSVMGridSearch(gammas=(0.05,), cs=(10.0,)).fit(Xp, yp).model_
    task = HybridLearner(PriorBank([priors]))
    Xt, yt = blobs(centres[4:], 3, rng, prefix="n")
    task.partial_fit(Xt, list(yt))
    taught = unknown_score(task.decision_function(Xt))
    far = unknown_score(task.decision_function(np.full((1, 5), 40.0)))
    threshold = LearnerConfig().unknown_threshold
    assert threshold == DEFAULT_UNKNOWN_THRESHOLD
    assert np.all(taught >= threshold)
    assert far[0] < threshold
