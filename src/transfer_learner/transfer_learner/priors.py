"""A bank of prior models evaluated in batches.

Prior models come in groups; the models of one group share their support samples
and kernel (a one-vs-all LS-SVM is one group), so evaluating every prior of a group
on m samples is one kernel block and one matrix product:
``P = k(X, S) @ A + b``. A library of 100,000 priors is many columns of ``A``
(or many groups), never a Python loop over models.
"""



from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from transfer_learner.errors import LabelError, ShapeError
from transfer_learner.lssvm import LSSVMModel
from transfer_learner.validation import FloatArray, IntArray


class PriorBank:
    """Prior models ``ĝ_j`` (one per column), evaluated together."""

    def __init__(self, groups: Sequence[LSSVMModel]) -> None:
        if len(groups) == 0:
            raise ShapeError("a prior bank needs at least one group of models")
        d = groups[0].n_features
        for g in groups:
            if g.n_features != d:
                raise ShapeError(
                    f"prior groups disagree on the descriptor dimension ({g.n_features} vs {d})"
                )
        names = [c for g in groups for c in g.classes]
        if len(set(names)) != len(names):
            raise LabelError("prior model names must be unique across the bank")
        self.groups: tuple[LSSVMModel, ...] = tuple(groups)
        self.names: tuple[str, ...] = tuple(names)
        sizes = [g.n_classes for g in groups]
        self._offsets: IntArray = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)

    @property
    def n_priors(self) -> int:
        """Number of prior models (columns)."""
        return len(self.names)

    @property
    def n_features(self) -> int:
        """Descriptor dimension the priors expect."""
        return self.groups[0].n_features

    def loo_auc(self) -> tuple[FloatArray, FloatArray]:
        """(AUC, z) of every prior's exact LOO outputs on its own training data.

        Priors built without these statistics count as fully reliable (1, +inf).
        """
        aucs = [g.loo_auc if g.loo_auc is not None else np.ones(g.n_classes) for g in self.groups]
        zs = [
            g.loo_auc_z if g.loo_auc_z is not None else np.full(g.n_classes, np.inf)
            for g in self.groups
        ]
        return np.concatenate(aucs), np.concatenate(zs)

    def eligible(
        self, min_auc: float | None, min_z: float | None
    ) -> NDArray[np.bool_] | None:
        """Priors whose own LOO AUC reaches ``min_auc`` and z-score ``min_z`` (None: no test)."""
        if min_auc is None and min_z is None:
            return None
        auc, z = self.loo_auc()
        ok = np.ones(self.n_priors, dtype=bool)
        if min_auc is not None:
            ok &= auc >= min_auc
        if min_z is not None:
            ok &= z >= min_z
        return ok

    def decision_function(self, X: FloatArray) -> FloatArray:
        """Outputs of every prior on every row of X, shape (m, n_priors)."""
        if len(self.groups) == 1:
            return self.groups[0].decision_function(X)
        out = np.empty((X.shape[0], self.n_priors))
        for gi, g in enumerate(self.groups):
            out[:, self._offsets[gi] : self._offsets[gi + 1]] = g.decision_function(X)
        return out

    def decision_row(self, x: FloatArray, x_sq: float) -> FloatArray:
        """Outputs of every prior on one sample with squared norm ``x_sq``, shape (n_priors,)."""
        if len(self.groups) == 1:
            return self.groups[0].decision_row(x, x_sq)
        return np.concatenate([g.decision_row(x, x_sq) for g in self.groups])

    def subset(self, columns: IntArray) -> "PriorBank":
        """A bank of the given priors only, in the given order (cheap to evaluate often)."""
        cols = np.asarray(columns, dtype=np.int64)
        if cols.ndim != 1 or cols.size == 0:
            raise ShapeError("a prior subset needs a non-empty 1-D list of columns")
        if np.any(cols < 0) or np.any(cols >= self.n_priors):
            raise ShapeError(f"prior columns out of range 0..{self.n_priors - 1}")
        group_of = np.searchsorted(self._offsets, cols, side="right") - 1
        parts: list[LSSVMModel] = []
        start = 0
        # Consecutive columns of one group stay one group, so the order is preserved.
        while start < cols.size:
            gi = int(group_of[start])
            stop = start
            while stop < cols.size and group_of[stop] == gi:
                stop += 1
            g = self.groups[gi]
            local = cols[start:stop] - self._offsets[gi]
            parts.append(
                LSSVMModel(
                    g.kernel, g.C, g.support, g.alpha[:, local], g.bias[local],
                    tuple(g.classes[int(i)] for i in local),
                    None if g.loo_auc is None else g.loo_auc[local],
                    None if g.loo_auc_z is None else g.loo_auc_z[local],
                )
            )
            start = stop
        return PriorBank(parts)
