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
    gamma: float
    C: float
    selection_accuracy: float
    n_samples: int
    selection: Selection


@dataclass(frozen=True)
class Priors:
    """Installed priors: the standardiser of their training set, the models, the choice."""

    standardizer: Standardizer
    model: LSSVMModel
    result: PriorTrainingResult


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
