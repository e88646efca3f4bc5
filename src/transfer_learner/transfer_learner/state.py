"""The façade's learned state as one record: what a save writes and a load gives back.

:class:`~transfer_learner.learner.TransferLearner` hands a :class:`LearnerState` to the
store (:mod:`transfer_learner.codec`, :mod:`transfer_learner.store`) and takes one back,
so the store never needs the façade and the façade never needs the file format.
"""

from dataclasses import dataclass

import numpy as np

from transfer_learner.hybrid import HybridLearner
from transfer_learner.lssvm import LSSVMModel, Selection
from transfer_learner.pa import KernelPA
from transfer_learner.settings import LearnerConfig, Method
from transfer_learner.standardize import Standardizer
from transfer_learner.validation import FloatArray

TaskLearner = HybridLearner | KernelPA


@dataclass(frozen=True)
class PriorTrainingResult:
    """What ``train_priors`` chose: the prior models and the selected hyperparameters."""

    priors: tuple[str, ...]
    """The prior classes (one one-vs-all LS-SVM each), in the models' order."""
    gamma: float
    """The chosen RBF kernel parameter of ``k(x, z) = exp(-gamma * |x - z|^2)`` on standardised
    descriptors (1 / squared standardised distance)."""
    C: float
    """The chosen regularisation (dimensionless; larger fits the training set closer)."""
    selection_accuracy: float
    """Accuracy (0..1) of the chosen (gamma, C) under ``selection``: leave-one-out or
    k-fold on the prior samples, not a held-out test set."""
    n_samples: int
    """Prior samples the models were trained on."""
    selection: Selection
    """How (gamma, C) was chosen: "loo" or "kfold"."""


@dataclass(frozen=True)
class Priors:
    """Installed priors: the standardiser of their training set, the models, the choice."""

    standardizer: Standardizer
    """Fitted on the prior samples (mean, scale and, for the within-class metric, a
    projection); every descriptor is standardised with it before a model sees it."""
    model: LSSVMModel
    """The prior LS-SVMs, on standardised descriptors."""
    result: PriorTrainingResult
    """What the training chose (reported by status and the fit_priors action)."""


@dataclass(frozen=True)
class LearnerState:
    """Everything a learner has learned (``config`` is the one it was saved with).

    ``task`` is the live task learner (shared, not copied): encode a state under the
    same lock as the changes to it.
    """

    config: LearnerConfig
    method: Method
    model_version: int
    names: tuple[str, ...] | None
    dim: int | None
    prior_X: FloatArray  # noqa: N815 -- the matrix keeps its mathematical name
    prior_labels: tuple[str, ...]
    priors: Priors | None
    task: TaskLearner | None

    @classmethod
    def empty(cls, config: LearnerConfig) -> "LearnerState":
        """A learner that has learned nothing yet."""
        return cls(config, config.method, 0, None, None, np.zeros((0, 0)), (), None, None)
