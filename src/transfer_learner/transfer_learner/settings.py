"""The façade's settings: only those a node parameter or a named experiment variant sets.

Everything else the façade needs is a fixed, documented constant here (size limits, the
k-fold split) rather than a setting nobody sets. ``MAX_TASK_SAMPLES`` is the task learner's
(:data:`transfer_learner.hybrid.MAX_TASK_SAMPLES`: what its factor may take in memory).
"""

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from transfer_learner.errors import ConfigError
from transfer_learner.hybrid import MAX_TASK_SAMPLES as MAX_TASK_SAMPLES
from transfer_learner.hybrid import HybridConfig
from transfer_learner.lssvm import SELECTIONS, Selection
from transfer_learner.novelty import DEFAULT_UNKNOWN_THRESHOLD
from transfer_learner.standardize import METRICS, Metric

Method = Literal["hybrid", "no_transfer"]
METHODS: tuple[Method, ...] = ("hybrid", "no_transfer")

KFOLD_FOLDS = 5
"""Folds of the k-fold (gamma, C) selection (``selection="kfold"``)."""
KFOLD_SEED = 0
"""Seed of the stratified k-fold split, so a retraining on the same data chooses the same."""
MAX_PRIOR_SAMPLES = 200_000
"""Prior samples a learner holds at most (about 100 MB of descriptors at 60 values)."""
MAX_CLASSES = 10_000
"""Classes of one task at most."""
MAX_GRID = 100
"""Values of a requested gamma or C grid at most."""
MAX_LABEL_LENGTH = 256
"""Characters of a label at most."""


@dataclass(frozen=True)
class LearnerConfig:
    """What a user sets: node parameters (method, feature_metric, unknown_threshold,
    max_descriptor_dim) and the experiments' variants (selection, metric, the task
    learner's Multi-KT options)."""

    selection: Selection = "loo"
    method: Method = "hybrid"
    # Chosen by the experiments (docs/results.md): the prior classes' within-class metric.
    metric: Metric = "within_class"
    hybrid: HybridConfig = field(default_factory=HybridConfig)
    # Chosen by the open-set experiment (transfer_learner.novelty, docs/results.md).
    unknown_threshold: float = DEFAULT_UNKNOWN_THRESHOLD
    max_features: int = 4096

    def __post_init__(self) -> None:
        if self.selection not in SELECTIONS:
            raise ConfigError(f"selection must be one of {SELECTIONS}, got {self.selection!r}")
        if self.method not in METHODS:
            raise ConfigError(f"method must be one of {METHODS}, got {self.method!r}")
        if self.metric not in METRICS:
            raise ConfigError(f"metric must be one of {METRICS}, got {self.metric!r}")
        if not np.isfinite(self.unknown_threshold):
            raise ConfigError("unknown_threshold must be finite")
        v = self.max_features
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise ConfigError(f"max_features must be a positive integer, got {v!r}")
