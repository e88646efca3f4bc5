"""Multiclass LS-SVM (one-vs-all) with exact leave-one-out and a fast (γ, C) search.

For class j the model solves

    [ Ω + I/C   1 ] [α_j]   [y_j]
    [ 1ᵀ        0 ] [b_j] = [ 0 ],     Ω_il = k(x_i, x_l),

and all classes share the system matrix, so it is factored once. The factor is the
eigendecomposition ``Ω = U diag(s) Uᵀ``: then ``(Ω + I/C)⁻¹ = U diag(1/(s + 1/C)) Uᵀ``
for every C at O(n²) per C, which makes a (γ, C) grid cost one O(n³) decomposition
per γ. The leave-one-out output of sample i is ``y_i - α_i / (H⁻¹)_ii`` (Cawley &
Talbot 2004), exact and free once α is known.
"""

# ruff: noqa: RUF001, RUF002 -- maths notation of docs/method.md (X, Y, Omega, Greek)

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.stats import rankdata

from transfer_learner.errors import ClassCountError, ConfigError, ShapeError
from transfer_learner.kernels import Kernel, KernelKind, median_heuristic_gamma, squared_norms
from transfer_learner.validation import (
    FloatArray,
    IntArray,
    as_matrix,
    bounded_grid,
    positive_float,
)

Selection = Literal["loo", "kfold"]
Progress = Callable[[int, int], None]
"""Told (candidates done, candidates in the grid) as the (γ, C) search goes."""
SELECTIONS: tuple[Selection, ...] = ("loo", "kfold")

DEFAULT_GAMMA_FACTORS: tuple[float, ...] = tuple(2.0**p for p in range(-4, 4))
"""Default γ grid as multiples of the median-distance heuristic ``1/median‖x - z‖²``."""
DEFAULT_CS: tuple[float, ...] = (0.1, 1.0, 10.0, 100.0, 1000.0, 10000.0)

GAMMA_RANGE: tuple[float, float] = (1e-9, 1e3)
"""RBF γ values accepted in a grid. Descriptors are standardised, so a squared distance
between two trials is of the order of the dimension (1 to a few thousand; a few hundred
with the within-class metric on the real data, where the default grid spans 3e-4..0.04).
Beyond 1e3 every pair of distinct trials gets kernel value 0 (each sample unrelated to
all others), below 1e-9 all get 1 (all alike, down to rounding): neither can classify."""
C_RANGE: tuple[float, float] = (1e-6, 1e8)
"""LS-SVM C values accepted in a grid (defaults 0.1..1e4). Below, the ridge 1/C drowns
the kernel and the system's bias row degenerates (C = 5e-324 gives 1/C = inf and NaN
models); above, the system is as ill-conditioned as the kernel matrix itself."""
_GAMMA_HINT = ("larger values make every pair of trials look unrelated, smaller ones make "
               "them all look alike; leave gammas empty for a grid fitted to the data")
_C_HINT = ("values outside make the LS-SVM system numerically singular; leave cs empty "
           "for the default grid")


def check_gammas(values: Sequence[float] | ArrayLike) -> FloatArray:
    """A γ grid of finite values in :data:`GAMMA_RANGE` (ConfigError naming one outside)."""
    return bounded_grid(values, "gammas", "gamma", *GAMMA_RANGE, _GAMMA_HINT)


def check_cs(values: Sequence[float] | ArrayLike) -> FloatArray:
    """A C grid of finite values in :data:`C_RANGE` (ConfigError naming one outside)."""
    return bounded_grid(values, "cs", "C", *C_RANGE, _C_HINT)


def chance_accuracy(y_idx: IntArray, n_classes: int) -> float:
    """Accuracy a classifier reaches without looking at the samples: max(1/K, majority rate)."""
    counts = np.bincount(y_idx, minlength=n_classes)
    return max(1.0 / n_classes, float(counts.max()) / max(int(counts.sum()), 1))


def one_vs_all_targets(y_idx: IntArray, n_classes: int) -> FloatArray:
    """±1 target matrix (n, K): +1 where sample i is of class j."""
    Y = -np.ones((y_idx.shape[0], n_classes))
    Y[np.arange(y_idx.shape[0]), y_idx] = 1.0
    return Y


class EigenSystem:
    """The LS-SVM system of one kernel matrix, solvable for any C and many right-hand sides.

    ``solve`` returns α (n, r), b (r,) and ``h = diag(H⁻¹)[:n]`` (n,), the LOO
    denominators.
    """

    def __init__(self, omega: FloatArray) -> None:
        if omega.ndim != 2 or omega.shape[0] != omega.shape[1] or omega.shape[0] == 0:
            raise ShapeError(f"kernel matrix must be square and non-empty, got {omega.shape}")
        s, U = np.linalg.eigh(omega)
        self.s: FloatArray = np.maximum(s, 0.0)
        self.U: FloatArray = U
        self.Ut1: FloatArray = U.sum(axis=0)
        self.U2: FloatArray = U * U

    def solve(
        self, C: float, Y: FloatArray, UtY: FloatArray | None = None
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """α, b and the LOO denominators for regularisation C and targets Y (n, r)."""
        w = 1.0 / (self.s + 1.0 / C)
        wUt1 = w * self.Ut1
        v = self.U @ wUt1
        d = float(self.Ut1 @ wUt1)
        UtY = self.U.T @ Y if UtY is None else UtY
        MinvY = self.U @ (w[:, None] * UtY)
        b = (v @ Y) / d
        alpha = MinvY - v[:, None] * b[None, :]
        h = self.U2 @ w - v * v / d
        return alpha, b, h


def loo_auc(scores: FloatArray, Y: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Per column: AUC of scores against ±1 labels, and its z-score under the no-skill null.

    ``z = (AUC - 0.5) / sqrt((n₊ + n₋ + 1) / (12 n₊ n₋))`` (Mann-Whitney). A column
    with no positives or no negatives gets AUC 0.5, z 0. Applied to a model's own
    exact LOO outputs it says whether the model generalises at all.
    """
    auc = np.full(scores.shape[1], 0.5)
    z = np.zeros(scores.shape[1])
    for j in range(scores.shape[1]):
        pos = Y[:, j] > 0
        n1 = int(pos.sum())
        n0 = pos.shape[0] - n1
        if n1 == 0 or n0 == 0:
            continue
        ranks = rankdata(scores[:, j])
        auc[j] = (float(ranks[pos].sum()) - n1 * (n1 + 1) / 2.0) / (n1 * n0)
        z[j] = (auc[j] - 0.5) / float(np.sqrt((n1 + n0 + 1) / (12.0 * n1 * n0)))
    return auc, z


def loo_outputs(Y: FloatArray, alpha: FloatArray, h: FloatArray) -> FloatArray:
    """Exact leave-one-out outputs ``y_i - α_i / h_i``.

    ``h_i`` is positive whenever n >= 2; for a lone sample (nothing left to train
    on) the output is 0, i.e. undecided, rather than a division by zero.
    """
    scale = float(np.max(h)) if h.size else 0.0
    ok = h > 1e-14 * max(scale, 1e-300)
    safe = np.where(ok, h, 1.0)
    out = Y - alpha / safe[:, None]
    out[~ok] = 0.0
    return out


@dataclass(frozen=True)
class LSSVMModel:
    """A fitted one-vs-all LS-SVM: ``g_j(x) = Σ_i α_ij k(x_i, x) + b_j``."""

    kernel: Kernel
    C: float
    support: FloatArray
    alpha: FloatArray
    bias: FloatArray
    classes: tuple[str, ...]
    loo_auc: FloatArray | None = None
    loo_auc_z: FloatArray | None = None

    def __post_init__(self) -> None:
        if self.support.ndim != 2 or self.support.shape[0] == 0:
            raise ShapeError(f"LS-SVM support must be a non-empty matrix, got {self.support.shape}")
        n = self.support.shape[0]
        if self.alpha.shape != (n, len(self.classes)) or self.bias.shape != (len(self.classes),):
            raise ShapeError(
                f"LS-SVM arrays disagree: support {self.support.shape}, alpha "
                f"{self.alpha.shape}, bias {self.bias.shape}, {len(self.classes)} classes"
            )
        for extra in (self.loo_auc, self.loo_auc_z):
            if extra is not None and extra.shape != (len(self.classes),):
                raise ShapeError("LS-SVM LOO AUC statistics need one value per class")
        positive_float(self.C, "C")
        # Cached once: the support's squared norms make one-sample evaluation cheap.
        object.__setattr__(self, "_support_sq", squared_norms(self.support))

    @property
    def n_features(self) -> int:
        """Descriptor dimension."""
        return int(self.support.shape[1])

    @property
    def n_classes(self) -> int:
        """Number of one-vs-all models."""
        return len(self.classes)

    def decision_function(self, X: FloatArray) -> FloatArray:
        """Outputs of every class model for every row of X, shape (m, K)."""
        scores: FloatArray = self.kernel(X, self.support) @ self.alpha + self.bias
        return scores

    def decision_row(self, x: FloatArray, x_sq: float) -> FloatArray:
        """Outputs of every class model for one sample (hot path of the online learner)."""
        k = self.kernel.row(x, self.support, x_sq, self._support_sq)  # type: ignore[attr-defined]
        out: FloatArray = k @ self.alpha + self.bias
        return out

    def predict_index(self, X: FloatArray) -> IntArray:
        """Index of the highest-scoring class per row."""
        out: IntArray = np.argmax(self.decision_function(X), axis=1).astype(np.int64)
        return out


def _encode(y: ArrayLike, n: int) -> tuple[NDArray[np.generic], IntArray]:
    arr = np.asarray(y)
    if arr.ndim != 1 or arr.shape[0] != n:
        raise ShapeError(f"y must be a vector of {n} labels, got shape {arr.shape}")
    classes, y_idx = np.unique(arr, return_inverse=True)
    if classes.shape[0] < 2:
        raise ClassCountError(f"need at least two classes, got {classes.shape[0]}")
    return classes, y_idx.astype(np.int64)


def _make_kernel(kind: KernelKind, gamma: float) -> Kernel:
    return Kernel(kind=kind, gamma=gamma)


class _Fitted:
    """Scores and labels of a fitted one-vs-all LS-SVM (``model_``, ``classes_``)."""

    model_: LSSVMModel
    classes_: NDArray[np.generic]

    def decision_function(self, X: ArrayLike) -> FloatArray:
        """One score per class and sample, shape (m, K)."""
        return self.model_.decision_function(as_matrix(X, "X", self.model_.n_features))

    def predict(self, X: ArrayLike) -> NDArray[np.generic]:
        """Predicted labels (argmax of the one-vs-all scores)."""
        out: NDArray[np.generic] = self.classes_[np.argmax(self.decision_function(X), axis=1)]
        return out


class LSSVMClassifier(_Fitted):
    """One-vs-all LS-SVM for fixed (γ, C); ``fit`` also gives the exact LOO outputs."""

    def __init__(self, gamma: float = 1.0, C: float = 1.0, kernel: KernelKind = "rbf") -> None:
        self.gamma = gamma
        self.C = C
        self.kernel = kernel

    def fit(self, X: ArrayLike, y: ArrayLike) -> "LSSVMClassifier":
        """Fit all one-vs-all models with one shared factorisation."""
        Xa = as_matrix(X, "X")
        classes, y_idx = _encode(y, Xa.shape[0])
        C = positive_float(self.C, "C")
        kernel = _make_kernel(self.kernel, self.gamma)
        Y = one_vs_all_targets(y_idx, classes.shape[0])
        system = EigenSystem(kernel(Xa))
        alpha, b, h = system.solve(C, Y)
        self.classes_ = classes
        self.loo_decision_: FloatArray = loo_outputs(Y, alpha, h)
        auc, z = loo_auc(self.loo_decision_, Y)
        self.model_ = LSSVMModel(
            kernel, C, Xa.copy(), alpha, b, tuple(str(c) for c in classes), auc, z
        )
        self.loo_accuracy_ = float(np.mean(np.argmax(self.loo_decision_, axis=1) == y_idx))
        return self


def stratified_folds(y_idx: IntArray, n_folds: int, seed: int) -> IntArray:
    """Fold number per sample, each class spread evenly over the folds (shuffled)."""
    rng = np.random.default_rng(seed)
    folds = np.empty(y_idx.shape[0], dtype=np.int64)
    offset = 0
    for c in np.unique(y_idx):
        members = rng.permutation(np.flatnonzero(y_idx == c))
        folds[members] = (np.arange(members.shape[0]) + offset) % n_folds
        offset += members.shape[0]
    return folds


@dataclass(frozen=True)
class GridScores:
    """Accuracy and squared error of every (γ, C) pair, shapes (n_gamma, n_C)."""

    gammas: FloatArray
    cs: FloatArray
    accuracy: FloatArray
    squared_error: FloatArray
    selection: Selection
    best: tuple[int, int] = field(default=(0, 0))


def grid_scores(
    X: FloatArray,
    y_idx: IntArray,
    n_classes: int,
    gammas: FloatArray,
    cs: FloatArray,
    selection: Selection = "loo",
    n_folds: int = 5,
    seed: int = 0,
    kernel: KernelKind = "rbf",
    progress: Progress | None = None,
) -> GridScores:
    """Score the grid by exact LOO or stratified k-fold CV; best = max accuracy, then min error.

    ``progress(done, total)`` is told after each scored (γ, C) candidate (by exact LOO) or
    each γ row (k-fold scores a row's C values together); an exception it raises (a
    cancel) ends the search.
    """
    Y = one_vs_all_targets(y_idx, n_classes)
    n = X.shape[0]
    acc = np.zeros((gammas.shape[0], cs.shape[0]))
    err = np.zeros_like(acc)
    if selection == "kfold":
        folds = stratified_folds(y_idx, n_folds, seed)
        fold_ids = [f for f in range(n_folds) if np.any(folds == f)]
    total = gammas.shape[0] * cs.shape[0]
    for gi, gamma in enumerate(gammas):
        omega = _make_kernel(kernel, float(gamma))(X)
        if selection == "loo":
            system = EigenSystem(omega)
            UtY = system.U.T @ Y
            for ci, C in enumerate(cs):
                alpha, _, h = system.solve(float(C), Y, UtY)
                if not np.isfinite(alpha).all():
                    err[gi, ci] = np.nan  # marked broken below
                else:
                    loo = loo_outputs(Y, alpha, h)
                    acc[gi, ci] = np.mean(np.argmax(loo, axis=1) == y_idx)
                    err[gi, ci] = np.mean((loo - Y) ** 2)
                if progress is not None:
                    progress(gi * cs.shape[0] + ci + 1, total)
            continue
        for f in fold_ids:
            te = folds == f
            tr = ~te
            system = EigenSystem(omega[np.ix_(tr, tr)])
            Ytr = Y[tr]
            UtY = system.U.T @ Ytr
            cross = omega[np.ix_(te, tr)]
            for ci, C in enumerate(cs):
                alpha, b, _ = system.solve(float(C), Ytr, UtY)
                out = cross @ alpha + b
                acc[gi, ci] += np.sum(np.argmax(out, axis=1) == y_idx[te])
                err[gi, ci] += np.sum((out - Y[te]) ** 2)
        if progress is not None:
            progress((gi + 1) * cs.shape[0], total)
    if selection == "kfold":
        acc /= n
        err /= n
    # A pair whose outputs are not finite (numerically singular system) is never chosen.
    broken = ~np.isfinite(err)
    acc[broken] = -1.0
    err[broken] = np.inf
    # Highest accuracy; among ties the lowest squared error (a smoother, better-calibrated fit).
    order = np.lexsort((err.ravel(), -acc.ravel()))
    best = np.unravel_index(int(order[0]), acc.shape)
    return GridScores(gammas, cs, acc, err, selection, (int(best[0]), int(best[1])))


class LSSVMGridSearch(_Fitted):
    """LS-SVM with (γ, C) chosen on a grid by exact LOO (default) or k-fold CV, then refit.

    ``gammas`` None uses :data:`DEFAULT_GAMMA_FACTORS` times the median heuristic (kept
    within :data:`GAMMA_RANGE`); ``cs`` None uses :data:`DEFAULT_CS`. Given grids must lie
    within :data:`GAMMA_RANGE` and :data:`C_RANGE`.
    """

    def __init__(
        self,
        gammas: Sequence[float] | None = None,
        cs: Sequence[float] | None = None,
        selection: Selection = "loo",
        n_folds: int = 5,
        random_state: int = 0,
        kernel: KernelKind = "rbf",
    ) -> None:
        self.gammas = gammas
        self.cs = cs
        self.selection = selection
        self.n_folds = n_folds
        self.random_state = random_state
        self.kernel = kernel

    def fit(
        self, X: ArrayLike, y: ArrayLike, progress: Progress | None = None
    ) -> "LSSVMGridSearch":
        """Search the grid, then refit on all of X with the best pair.

        ``progress(done, total)`` follows the search (see :func:`grid_scores`); raising in
        it (e.g. a cancel) stops the fit and leaves the estimator as it was.
        """
        Xa = as_matrix(X, "X")
        classes, y_idx = _encode(y, Xa.shape[0])
        if self.selection not in SELECTIONS:
            raise ConfigError(f"selection must be one of {SELECTIONS}, got {self.selection!r}")
        if self.selection == "kfold":
            if not isinstance(self.n_folds, int) or self.n_folds < 2:
                raise ConfigError(f"n_folds must be an integer >= 2, got {self.n_folds!r}")
            if Xa.shape[0] < self.n_folds:
                raise ClassCountError(
                    f"{Xa.shape[0]} samples are too few for {self.n_folds}-fold CV"
                )
        elif Xa.shape[0] < 2:
            raise ClassCountError("leave-one-out needs at least two samples")
        if self.gammas is None:
            base = median_heuristic_gamma(Xa) if self.kernel == "rbf" else 1.0
            gammas = np.unique(np.clip(base * np.asarray(DEFAULT_GAMMA_FACTORS), *GAMMA_RANGE))
        else:
            gammas = check_gammas(self.gammas)
        cs = check_cs(DEFAULT_CS if self.cs is None else self.cs)
        scores = grid_scores(
            Xa, y_idx, classes.shape[0], gammas, cs, self.selection, self.n_folds,
            self.random_state, self.kernel, progress,
        )
        gi, ci = scores.best
        self.scores_ = scores
        self.gamma_ = float(gammas[gi])
        self.C_ = float(cs[ci])
        self.score_ = float(scores.accuracy[gi, ci])
        final = LSSVMClassifier(self.gamma_, self.C_, self.kernel).fit(Xa, y)
        self.classes_ = final.classes_
        self.model_ = final.model_
        self.loo_accuracy_ = final.loo_accuracy_
        return self
