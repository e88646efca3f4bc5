"""What the façade's calls answer: prepared priors, a learned sample, a classification."""

from dataclasses import dataclass

from transfer_learner.lssvm import LSSVMModel
from transfer_learner.standardize import Standardizer
from transfer_learner.state import PriorTrainingResult
from transfer_learner.validation import FloatArray


@dataclass(frozen=True)
class PreparedPriors:
    """Trained priors not yet installed (so training can run outside the node's lock)."""

    result: PriorTrainingResult
    standardizer: Standardizer
    model: LSSVMModel
    X: FloatArray
    labels: tuple[str, ...]
    names: tuple[str, ...] | None
    from_collected: bool
    base_version: int


@dataclass(frozen=True)
class AddSampleResult:
    """Outcome of one task sample: the prediction made before learning from it."""

    predicted_label: str
    was_correct: bool
    new_class: bool
    n_samples: int


@dataclass(frozen=True)
class Classification:
    """Answer for one descriptor; ``prior_weights`` are λ of the winning class over ``priors``."""

    label: str
    classes: tuple[str, ...]
    scores: tuple[float, ...]
    confidence: float
    unknown: bool
    priors: tuple[str, ...]
    prior_weights: tuple[float, ...]
