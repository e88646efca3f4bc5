"""What the task learners share: the sample store, the class registry, the PA-I step.

Every task learner keeps its samples in preallocated arrays (grown by doubling) together
with a coefficient matrix ``A`` (sample x class), so a class score is one kernel row
times ``A`` (plus, for the transfer learner, its prior terms). The PA-I step serves the
no-transfer baseline (and the experiments' paper hybrid).

These learners are the engine under :class:`~transfer_learner.learner.TransferLearner`,
which validates every array and label where it enters the library: ``learn_one``,
``decision_function`` and ``predict`` take finite float64 arrays of ``n_features``
columns and valid labels and do not check them again. ``partial_fit`` is a batch entry
point of its own (experiments, tests) and validates its batch once.
"""



from collections.abc import Sequence
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from transfer_learner.errors import ConfigError, ShapeError
from transfer_learner.kernels import Kernel
from transfer_learner.multikt import MultiKTConfig, task_regularisation
from transfer_learner.priors import PriorBank
from transfer_learner.validation import FloatArray, as_matrix, check_label

MulticlassMode = Literal["ova", "crammer"]
MULTICLASS_MODES: tuple[MulticlassMode, ...] = ("ova", "crammer")


def check_choice(value: object, options: tuple[str, ...], name: str) -> None:
    """ConfigError unless value is one of options."""
    if value not in options:
        raise ConfigError(f"{name} must be one of {options}, got {value!r}")


class OnlineLearner:
    """Sample store, class registry and kernel-expansion scores shared by the task learners."""

    max_rows: int | None = None
    """Most samples a learner of this class allocates room for (None: no bound)."""

    def __init__(self, kernel: Kernel, n_features: int, eta: float = 1.0) -> None:
        self.kernel = kernel
        self.n_features = int(n_features)
        self.eta = float(eta)
        self._n = 0
        self._cap = 16
        self._mcap = 4
        self._X = np.zeros((self._cap, self.n_features))
        self._xsq = np.zeros(self._cap)
        self._y = np.zeros(self._cap, dtype=np.int64)
        self._A = np.zeros((self._cap, self._mcap))
        self._classes: list[str] = []
        self._index: dict[str, int] = {}
        self._counts: list[int] = []

    # -- registry -------------------------------------------------------------------
    @property
    def classes(self) -> tuple[str, ...]:
        """Class labels in the order they were first seen."""
        return tuple(self._classes)

    @property
    def n_classes(self) -> int:
        """Number of classes opened so far."""
        return len(self._classes)

    @property
    def n_samples(self) -> int:
        """Number of labelled samples learned from."""
        return self._n

    @property
    def samples_per_class(self) -> tuple[int, ...]:
        """Sample count of every class, in :attr:`classes` order."""
        return tuple(self._counts)

    @property
    def samples(self) -> FloatArray:
        """The stored task samples (a copy), shape (n, d)."""
        return self._X[: self._n].copy()

    @property
    def sample_labels(self) -> tuple[str, ...]:
        """Labels of the stored samples."""
        return tuple(self._classes[int(i)] for i in self._y[: self._n])

    def _grow_rows(self, need: int) -> None:
        if need <= self._cap:
            return
        cap = max(need, 2 * self._cap)
        if self.max_rows is not None:
            cap = max(need, min(cap, self.max_rows))
        self._X = resize(self._X, (cap, self.n_features))
        self._xsq = resize(self._xsq, (cap,))
        self._y = resize(self._y, (cap,))
        self._A = resize(self._A, (cap, self._mcap))
        self._grow_rows_extra(cap)
        self._cap = cap

    def _grow_cols(self, need: int) -> None:
        if need <= self._mcap:
            return
        mcap = max(need, 2 * self._mcap)
        self._A = resize(self._A, (self._cap, mcap))
        self._grow_cols_extra(mcap)
        self._mcap = mcap

    def _grow_rows_extra(self, cap: int) -> None:
        """Hook for subclasses with more per-sample arrays."""

    def _grow_cols_extra(self, mcap: int) -> None:
        """Hook for subclasses with more per-class arrays."""

    def _open_class(self, label: str) -> int:
        self._grow_cols(len(self._classes) + 1)
        c = len(self._classes)
        self._classes.append(label)
        self._index[label] = c
        self._counts.append(0)
        return c

    def _store(self, x: FloatArray, xsq: float, c: int) -> int:
        self._grow_rows(self._n + 1)
        i = self._n
        self._X[i] = x
        self._xsq[i] = xsq
        self._y[i] = c
        self._A[i, :] = 0.0
        self._n += 1
        self._counts[c] += 1
        return i

    def _krow(self, x: FloatArray, xsq: float) -> FloatArray:
        n = self._n
        return self.kernel.row(x, self._X[:n], xsq, self._xsq[:n])

    def _expansion(self, X: FloatArray) -> FloatArray:
        """``Σ_i A_ic k(x_i, x)`` for every row x of X and class c, shape (m, n_classes)."""
        n, M = self._n, len(self._classes)
        if n == 0:
            return np.zeros((X.shape[0], M))
        out: FloatArray = self.kernel(X, self._X[:n]) @ self._A[:n, :M]
        return out

    # -- PA step ----------------------------------------------------------------------
    def _pa_coefficients(
        self, fm: FloatArray, c: int, norm2: float, mode: MulticlassMode, skip: int = -1
    ) -> FloatArray:
        """Coefficients θ_c y_c of one PA-I step from the margin scores fm (M,)."""
        M = fm.shape[0]
        if norm2 <= 0.0:
            return np.zeros(M)
        if mode == "ova":
            # θ_c y_c = y_c min(η, max(0, 1 - y_c f_c) / ‖x'‖²), written for few array calls.
            coef = fm + 1.0
            coef[c] = 1.0 - fm[c]
            np.maximum(coef, 0.0, out=coef)
            coef *= 1.0 / norm2
            np.minimum(coef, self.eta, out=coef)
            coef[c] = -coef[c]
            coef *= -1.0
            if skip >= 0:
                coef[skip] = 0.0
            return coef
        coef = np.zeros(M)
        if M < 2:
            return coef
        wrong = fm.copy()
        wrong[c] = -np.inf
        r = int(np.argmax(wrong))
        gap_loss = max(0.0, 1.0 - (float(fm[c]) - float(fm[r])))
        theta = min(self.eta, gap_loss / (2.0 * norm2))
        coef[c] = theta
        coef[r] = -theta
        return coef

    # -- public API ------------------------------------------------------------------
    def predict(self, X: FloatArray) -> list[str]:
        """Predicted label per row of X (argmax of :meth:`decision_function`)."""
        scores = self.decision_function(X)
        return [self._classes[int(i)] for i in np.argmax(scores, axis=1)]

    def decision_function(self, X: FloatArray) -> FloatArray:
        """Scores (m, n_classes)."""
        raise NotImplementedError

    def learn_one(self, x: FloatArray, label: str, return_prediction: bool = False) -> str | None:
        """Learn one labelled sample; optionally return the prediction made before it."""
        raise NotImplementedError

    def partial_fit(self, X: ArrayLike, labels: Sequence[str]) -> "OnlineLearner":
        """Learn the rows of X in order (validated as a whole first: a batch entry point)."""
        Xa = as_matrix(X, "X", self.n_features)
        if len(labels) != Xa.shape[0]:
            raise ShapeError(f"{len(labels)} labels for {Xa.shape[0]} samples")
        labs = [check_label(v) for v in labels]
        for row, lab in zip(Xa, labs, strict=True):
            self.learn_one(row, lab)
        return self


class PriorTaskLearner(OnlineLearner):
    """A task learner that transfers from a prior bank (the shipped and the paper's hybrids).

    The priors fix its defaults: their kernel (unless ``kernel`` is given), the task's C
    (``C`` None: the priors', :func:`~transfer_learner.multikt.task_regularisation`), and
    which priors Multi-KT may weight at all (``multikt``'s negative-transfer guard, as
    :meth:`~transfer_learner.priors.PriorBank.eligible`).
    """

    def __init__(self, priors: PriorBank, multikt: MultiKTConfig, C: float | None = None,
                 kernel: Kernel | None = None, eta: float = 1.0) -> None:
        super().__init__(kernel or priors.groups[0].kernel, priors.n_features, eta)
        self.priors = priors
        self.C = task_regularisation(C, priors)
        self._eligible = priors.eligible(multikt.min_prior_auc, multikt.min_prior_z)


def resize(arr: NDArray[Any], shape: tuple[int, ...]) -> NDArray[Any]:
    out = np.zeros(shape, dtype=arr.dtype)
    sl = tuple(slice(0, min(a, b)) for a, b in zip(arr.shape, shape, strict=True))
    out[sl] = arr[sl]
    return out
