"""The evaluation protocol of the paper's Fig. 3 (docs/method.md section 7), on any data.

Priors: K textures, ``n_prior_train`` training and ``n_prior_test`` test trials each.
New task: M textures, ``n_new_train`` training and ``n_new_test`` test trials each.
Round t presents the t-th training trial of every new texture, in a random order;
after each round every learner is scored on all M x ``n_new_test`` test trials. All
learners of one repetition see the same splits and the same order.

Prior training is the learner façade's own (:meth:`TransferLearner.prepare_priors`:
standardisation with the prior training statistics, LS-SVM with (gamma, C) chosen by
the façade's selection rule); the task learners are built as
:meth:`TransferLearner.reset_task` builds them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import NDArray
from transfer_learner.learner import LearnerConfig, TransferLearner
from transfer_learner.lssvm import LSSVMModel
from transfer_learner.online_base import OnlineLearner
from transfer_learner.priors import PriorBank
from transfer_learner.standardize import Standardizer

from experiments.datasets import DescriptorSet
from experiments.errors import ProtocolError

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


@dataclass(frozen=True)
class Protocol:
    """Trial counts of one experiment (the paper's: 30/20 per prior, 10/20 per new texture)."""

    n_prior_train: int = 30
    n_prior_test: int = 20
    n_new_train: int = 10
    n_new_test: int = 20

    def __post_init__(self) -> None:
        for name, value in asdict(self).items():
            if not isinstance(value, int) or value < 1:
                raise ProtocolError(f"{name} must be an integer >= 1, got {value!r}")

    @property
    def per_prior(self) -> int:
        """Trials needed per prior texture."""
        return self.n_prior_train + self.n_prior_test

    @property
    def per_new(self) -> int:
        """Trials needed per new texture."""
        return self.n_new_train + self.n_new_test

    @property
    def pool_size(self) -> int:
        """Trials per texture a data pool must hold for this protocol."""
        return max(self.per_prior, self.per_new)

    def t_values(self) -> list[int]:
        """The evaluation points t = 1 .. n_new_train."""
        return list(range(1, self.n_new_train + 1))


@dataclass(frozen=True)
class Split:
    """Row indices of one repetition; ``rounds[t]`` lists (row, label) in presentation order."""

    priors: tuple[str, ...]
    new: tuple[str, ...]
    prior_train: IntArray
    prior_train_labels: tuple[str, ...]
    prior_test: IntArray
    prior_test_labels: tuple[str, ...]
    rounds: tuple[tuple[tuple[int, str], ...], ...]
    new_test: IntArray
    new_test_labels: tuple[str, ...]


def draw_split(
    data: DescriptorSet,
    priors: Sequence[str],
    new: Sequence[str],
    protocol: Protocol,
    rng: np.random.Generator,
) -> Split:
    """Random disjoint train/test trials per texture and a random interleaved order."""
    if len(priors) < 2:
        raise ProtocolError(f"need at least 2 prior textures, got {len(priors)}")
    if len(new) < 2:
        raise ProtocolError(f"need at least 2 new textures, got {len(new)}")
    if set(priors) & set(new):
        raise ProtocolError(f"textures both prior and new: {sorted(set(priors) & set(new))}")

    def shuffled(c: str, kind: str, needed: int) -> IntArray:
        """The texture's trials in random order; at least ``needed`` of them."""
        idx: IntArray = rng.permutation(data.indices(c))
        if idx.size < needed:
            raise ProtocolError(
                f"{kind} texture {c!r} has {idx.size} trials, the protocol needs {needed}")
        return idx

    ptr: list[int] = []
    pte: list[int] = []
    for c in priors:
        idx = shuffled(c, "prior", protocol.per_prior)
        ptr.extend(idx[: protocol.n_prior_train].tolist())
        pte.extend(idx[protocol.n_prior_train : protocol.per_prior].tolist())
    train: dict[str, IntArray] = {}
    nte: list[int] = []
    for c in new:
        idx = shuffled(c, "new", protocol.per_new)
        train[c] = idx[: protocol.n_new_train]
        nte.extend(idx[protocol.n_new_train : protocol.per_new].tolist())
    rounds = []
    for t in range(protocol.n_new_train):
        order = rng.permutation(len(new))
        rounds.append(tuple((int(train[new[j]][t]), new[j]) for j in order))
    return Split(
        priors=tuple(priors),
        new=tuple(new),
        prior_train=np.asarray(ptr, dtype=np.int64),
        prior_train_labels=tuple(c for c in priors for _ in range(protocol.n_prior_train)),
        prior_test=np.asarray(pte, dtype=np.int64),
        prior_test_labels=tuple(c for c in priors for _ in range(protocol.n_prior_test)),
        rounds=tuple(rounds),
        new_test=np.asarray(nte, dtype=np.int64),
        new_test_labels=tuple(c for c in new for _ in range(protocol.n_new_test)),
    )


@dataclass(frozen=True)
class TrainedPriors:
    """Prior LS-SVMs as the façade trains them, and their accuracy on the prior test trials."""

    standardizer: Standardizer
    model: LSSVMModel
    gamma: float
    C: float
    test_accuracy: float

    @property
    def bank(self) -> PriorBank:
        """The models as the bank the hybrid reads."""
        return PriorBank([self.model])


def train_priors(
    data: DescriptorSet,
    split: Split,
    config: LearnerConfig,
    shuffle_rng: np.random.Generator | None = None,
) -> TrainedPriors:
    """The façade's prior training on the split's prior trials.

    ``shuffle_rng`` permutes the training labels first (priors of pure noise); the test
    accuracy is always measured against the true labels.
    """
    labels = list(split.prior_train_labels)
    if shuffle_rng is not None:
        labels = [labels[i] for i in shuffle_rng.permutation(len(labels))]
    prepared = TransferLearner(config).prepare_priors(
        data.X[split.prior_train], labels, names=data.names, require_skill=shuffle_rng is None
    )
    Z_test = prepared.standardizer.transform(data.X[split.prior_test])
    pred = np.asarray(prepared.model.classes)[prepared.model.predict_index(Z_test)]
    acc = float(np.mean(pred == np.asarray(split.prior_test_labels)))
    return TrainedPriors(
        prepared.standardizer, prepared.model, prepared.result.gamma, prepared.result.C, acc
    )


def learning_curve(
    learner: OnlineLearner,
    data: DescriptorSet,
    split: Split,
    standardizer: Standardizer,
) -> FloatArray:
    """Accuracy on the new test trials after each round of the split, shape (n_rounds,)."""
    Z_test = standardizer.transform(data.X[split.new_test])
    truth = np.asarray(split.new_test_labels)
    acc = np.zeros(len(split.rounds))
    for t, rnd in enumerate(split.rounds):
        rows = np.asarray([r for r, _ in rnd], dtype=np.int64)
        learner.partial_fit(standardizer.transform(data.X[rows]), [lab for _, lab in rnd])
        acc[t] = float(np.mean(np.asarray(learner.predict(Z_test)) == truth))
    return acc
