"""Multi-KT prior selection (Tommasi, Orabona & Caputo, CVPR 2010), batched over classes.

For each new class c (one-vs-all, ``y = ±1``) the biased LS-SVM

    min ½‖w - Σ_j λ_j ŵ_j‖² + (C/2) Σ_i ζ_i (y_i - w·φ(x_i) - b)²

has the solution ``α = a - A λ`` with ``[a; b_a] = G⁻¹[y; 0]``,
``[A; b_A] = G⁻¹[P; 0]``, ``G = [[Ω + diag(1/(Cζ)), 1], [1ᵀ, 0]]`` and
``P_ij = ĝ_j(x_i)``. The LOO output is ``ỹ_i = y_i - (a_i - A_i λ)/(G⁻¹)_ii``, so the
ζ-weighted LOO hinge loss is ``Σ_i ζ_i max(0, y_i (a_i - A_i λ)/(G⁻¹)_ii)``, convex
and piecewise linear in λ; it is minimised under ``‖λ‖₂ ≤ 1`` by projected
subgradient descent from λ = 0 (no transfer), keeping the best λ seen
(:mod:`transfer_learner.lambda_search`).

Scale: all classes are solved in one batch (stacked inverses and matrix products),
and with many priors a cheap pre-selection keeps, per class, the ``top_k`` priors
whose outputs correlate most (in absolute value, class-balanced) with the labels;
λ is optimised over those only. With at most ``top_k`` priors the search is
exhaustive.
"""

# ruff: noqa: RUF002 -- maths notation of docs/method.md (X, Y, Omega, Greek)

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from transfer_learner.errors import ClassCountError, ConfigError, ShapeError
from transfer_learner.kernels import Kernel
from transfer_learner.lambda_search import (
    LambdaSolver,
    hinge,
    shared_problem,
    subgradient_solver,
)
from transfer_learner.lssvm import one_vs_all_targets
from transfer_learner.priors import PriorBank
from transfer_learner.validation import FloatArray, IntArray, as_matrix, positive_float


@dataclass(frozen=True)
class MultiKTConfig:
    """Options of the prior selection (its own defaults are the paper's Multi-KT).

    ``top_k`` None disables pre-selection (every prior is a candidate).
    ``optimize_lambda`` False fixes λ = 0, i.e. a plain (class-balanced) LS-SVM with no
    transfer. ``min_prior_auc`` / ``min_prior_z`` (None: no test) keep priors that fail
    their own LOO out of any weight (the negative-transfer guard).
    """

    class_balance: bool = True
    optimize_lambda: bool = True
    max_iter: int = 50
    radius: float = 1.0
    top_k: int | None = 50
    min_prior_auc: float | None = 0.8
    min_prior_z: float | None = 3.0

    def __post_init__(self) -> None:
        if not isinstance(self.max_iter, int) or self.max_iter < 1:
            raise ConfigError(f"max_iter must be an integer >= 1, got {self.max_iter!r}")
        positive_float(self.radius, "radius")
        if self.top_k is not None and (not isinstance(self.top_k, int) or self.top_k < 1):
            raise ConfigError(f"top_k must be None or an integer >= 1, got {self.top_k!r}")
        if self.min_prior_z is not None and not np.isfinite(self.min_prior_z):
            raise ConfigError("min_prior_z must be None or finite")
        if self.min_prior_auc is not None and not 0.0 <= self.min_prior_auc <= 1.0:
            raise ConfigError(
                f"min_prior_auc must be None or in [0, 1], got {self.min_prior_auc!r}"
            )


@dataclass(frozen=True)
class MultiKTSolution:
    """Per-class models ``f_c(x) = Σ_j λ_cj ĝ_j(x) + Σ_i α_ic k(x_i, x) + b_c``.

    ``candidates[c]`` are the prior indices λ_c refers to (the same for every class
    when the search is exhaustive), ``usable[c]`` marks those allowed a non-zero
    weight (reliable and relevant enough); ``loo_loss`` and ``loo_loss_zero`` are the
    weighted LOO hinge losses at the chosen λ and at λ = 0; ``loo`` (n, M) are the
    LOO outputs ``ỹ`` at the chosen λ (0 where undefined, n = 1).
    """

    candidates: IntArray
    usable: NDArray[np.bool_]
    lam: FloatArray
    alpha: FloatArray
    bias: FloatArray
    loo_loss: FloatArray
    loo_loss_zero: FloatArray
    loo: FloatArray

    @property
    def n_classes(self) -> int:
        """Number of class models."""
        return int(self.bias.shape[0])

    def lambda_dense(self, n_priors: int) -> FloatArray:
        """λ of every class over all priors, shape (M, n_priors), zero for non-candidates."""
        if self.candidates.shape[1] == n_priors:  # every prior a candidate, in order
            return self.lam.copy()
        out = np.zeros((self.n_classes, n_priors))
        np.put_along_axis(out, self.candidates, self.lam, axis=1)
        return out


def balance_weights(Y: FloatArray, class_balance: bool = True) -> FloatArray:
    """ζ (M, n): ``n/(2n₊)`` for positives and ``n/(2n₋)`` for negatives of each class.

    A class with no negatives (or no positives) gets weight 1 everywhere, so the
    weights stay finite in every degenerate case.
    """
    n = Y.shape[0]
    Yt = Y.T
    if not class_balance:
        return np.ones_like(Yt)
    n_pos = np.sum(Yt > 0, axis=1, keepdims=True).astype(np.float64)
    n_neg = n - n_pos
    both = (n_pos > 0) & (n_neg > 0)
    w_pos = np.where(both, n / (2.0 * np.maximum(n_pos, 1.0)), 1.0)
    w_neg = np.where(both, n / (2.0 * np.maximum(n_neg, 1.0)), 1.0)
    zeta: FloatArray = np.where(Yt > 0, w_pos, w_neg)
    return zeta


def relevance(P: FloatArray, Y: FloatArray, zeta: FloatArray) -> FloatArray:
    """|class-balanced mean of σ_j over positives − over negatives| (M, K), in [0, 2].

    The covariance of the clipped prior outputs σ = clip(ĝ, −1, 1) with the
    balanced labels: a prior that rejects positives and negatives alike scores 0.
    """
    S = np.clip(P, -1.0, 1.0)
    Yt = Y.T
    wp = np.where(Yt > 0, zeta, 0.0)
    wn = np.where(Yt > 0, 0.0, zeta)
    sp = wp.sum(axis=1, keepdims=True)
    sn = wn.sum(axis=1, keepdims=True)
    both = (sp > 0) & (sn > 0)
    diff = (wp / np.where(sp > 0, sp, 1.0)) @ S - (wn / np.where(sn > 0, sn, 1.0)) @ S
    out: FloatArray = np.where(both, np.abs(diff), 0.0)
    return out


def preselect(
    P: FloatArray,
    Y: FloatArray,
    zeta: FloatArray | None,
    top_k: int | None,
    eligible: NDArray[np.bool_] | None = None,
) -> tuple[IntArray, NDArray[np.bool_]]:
    """Candidate priors per class (M, k) and which of them may get a weight (M, k).

    Candidates are the ``top_k`` most relevant priors (see :func:`relevance`; all
    priors when there are at most ``top_k``). A candidate is usable when it is
    ``eligible`` (reliable on its own data). ``zeta`` None means unit sample weights.
    Cost O(M·n·K): two matrix products and a partial sort.
    """
    n_priors = P.shape[1]
    M = Y.shape[1]
    if top_k is None or n_priors <= top_k:  # every prior a candidate: no scores to rank
        cand = np.repeat(np.arange(n_priors, dtype=np.int64)[None, :], M, axis=0)
        ok = np.ones(n_priors, dtype=bool) if eligible is None else eligible
        return cand, np.repeat(ok[None, :], M, axis=0)
    score = relevance(P, Y, np.ones((M, Y.shape[0])) if zeta is None else zeta)
    if eligible is not None:
        score = np.where(eligible[None, :], score, -1.0)
    idx = np.argpartition(-score, top_k - 1, axis=1)[:, :top_k]
    cand = np.sort(idx, axis=1).astype(np.int64)
    picked = np.take_along_axis(score, cand, axis=1)
    usable: NDArray[np.bool_] = picked >= 0.0
    return cand, usable


@dataclass(frozen=True)
class SharedSystem:
    """``(Ω + I/C)⁻¹`` applied to what Multi-KT needs, shared by every class (no class weights).

    ``v = M⁻¹1`` (n,), ``MinvY = M⁻¹Y`` (n, M), ``MinvP = M⁻¹P`` (n, K) and ``diag`` the
    diagonal of ``M⁻¹`` (n,), with ``M = Ω + I/C``. A batch solve builds it from the inverse;
    the online learner keeps it up to date sample by sample (:mod:`transfer_learner.hybrid`).
    """

    v: FloatArray
    MinvY: FloatArray
    MinvP: FloatArray
    diag: FloatArray

    @classmethod
    def from_inverse(cls, Minv: FloatArray, Y: FloatArray, P: FloatArray) -> "SharedSystem":
        """The system of an explicit inverse ``M⁻¹`` (n, n)."""
        return cls(Minv.sum(axis=1), Minv @ Y, Minv @ P, np.diagonal(Minv).copy())


def fit_multikt(
    omega: FloatArray,
    Y: FloatArray,
    P: FloatArray,
    C: float,
    config: MultiKTConfig | None = None,
    eligible: NDArray[np.bool_] | None = None,
    fixed_lambda: FloatArray | None = None,
    solver: LambdaSolver | None = None,
) -> MultiKTSolution:
    """Multi-KT for all classes of Y (n, M, entries ±1) given Ω (n, n) and P (n, K).

    ``eligible`` (K,) excludes priors from any weight (e.g. those that failed their
    own LOO, see :meth:`PriorBank.eligible`). ``fixed_lambda`` (M, K) skips the
    selection and evaluates the models and LOO outputs at that λ. ``solver`` replaces
    the library's λ search (the tests check it against an exact one). Either takes the
    per-class path even without class weights; otherwise that case is
    :func:`fit_multikt_shared`.

    Sound for every n >= 1: a sample whose LOO is undefined (n = 1) is left out of the
    LOO loss, and a class with only positives or only negatives gets unit weights.
    """
    cfg = config or MultiKTConfig()
    n, M = Y.shape
    if omega.shape != (n, n):
        raise ShapeError(f"kernel matrix shape {omega.shape} does not match {n} samples")
    _check_problem(Y, P, eligible, fixed_lambda)
    C = positive_float(C, "C")
    if not cfg.class_balance and fixed_lambda is None and solver is None:
        inv = np.asarray(np.linalg.inv(omega + np.eye(n) / C), dtype=np.float64)
        return fit_multikt_shared(SharedSystem.from_inverse(inv, Y, P), Y, P, cfg, eligible)
    zeta = balance_weights(Y, cfg.class_balance)
    cand, usable = _candidates(P, Y, zeta, cfg, fixed_lambda, eligible)
    # Unusable candidates get a zero column: no effect on alpha, no gradient, λ stays 0.
    Pc = np.transpose(P[:, cand], (1, 0, 2)) * usable[:, None, :]  # (M, n, k)
    Mmat = np.broadcast_to(omega, (M, n, n)).copy()
    diag = np.arange(n)
    Mmat[:, diag, diag] += 1.0 / (C * zeta)
    Minv = np.linalg.inv(Mmat)
    v = Minv.sum(axis=2)
    Yt = Y.T
    rhs = np.concatenate([Yt[:, :, None], Pc], axis=2)  # (M, n, 1 + k)
    MinvR = np.matmul(Minv, rhs)
    return _solve(Yt, zeta, cand, usable, v, np.diagonal(Minv, axis1=1, axis2=2),
                  MinvR[:, :, 0], MinvR[:, :, 1:], rhs, cfg, fixed_lambda, solver)


def fit_multikt_shared(
    system: SharedSystem,
    Y: FloatArray,
    P: FloatArray,
    config: MultiKTConfig | None = None,
    eligible: NDArray[np.bool_] | None = None,
) -> MultiKTSolution:
    """:func:`fit_multikt` without class weights, from the shared system's products.

    No n × n work: without class weights the LOO denominators ``h = diag(M⁻¹) − v²/(1ᵀv)``
    and the prior part ``A = M⁻¹P − v bᵀ`` (``b = Pᵀv/(1ᵀv)``) are the same for every
    class; with ``a = M⁻¹Y − v b_aᵀ`` the LOO hinge problem of class m is
    ``r_i = y_im a_im/h_i``, ``R_i = y_im A_i/h_i`` over the priors it may weigh
    (:func:`~transfer_learner.lambda_search.shared_problem`, O(M·n·k) per search step).
    An online learner that keeps the system current thus refits exactly at every sample.
    """
    cfg = config or MultiKTConfig()
    if cfg.class_balance:
        raise ConfigError("a shared system has no class weights: class_balance must be False")
    M = Y.shape[1]
    _check_problem(Y, P, eligible, None)
    cand, usable = preselect(P, Y, None, cfg.top_k, eligible)
    every = cand.shape[1] == P.shape[1]  # then cand[m] is 0..K-1
    if every:
        mask = usable.astype(np.float64)
    else:
        mask = np.zeros((M, P.shape[1]))
        np.put_along_axis(mask, cand, usable.astype(np.float64), axis=1)
    alpha, bias, dense, loo, loss, loss0 = shared_problem(
        system.v, system.diag, system.MinvY, system.MinvP, Y, P, mask, cfg.radius,
        cfg.max_iter if cfg.optimize_lambda else 0)
    return MultiKTSolution(candidates=cand, usable=usable,
                           lam=dense if every else np.take_along_axis(dense, cand, axis=1),
                           alpha=alpha, bias=bias, loo_loss=loss, loo_loss_zero=loss0, loo=loo)


def _check_problem(Y: FloatArray, P: FloatArray, eligible: NDArray[np.bool_] | None,
                   fixed_lambda: FloatArray | None) -> None:
    n, M = Y.shape
    if P.ndim != 2 or P.shape[0] != n or P.shape[1] == 0:
        raise ShapeError(f"prior outputs must have shape ({n}, n_priors), got {P.shape}")
    if M == 0:
        raise ClassCountError("Multi-KT needs at least one class")
    if eligible is not None and eligible.shape != (P.shape[1],):
        raise ShapeError(f"eligible must have shape ({P.shape[1]},), got {eligible.shape}")
    if fixed_lambda is not None and fixed_lambda.shape != (M, P.shape[1]):
        raise ShapeError(f"fixed_lambda must have shape {(M, P.shape[1])}")


def _candidates(P: FloatArray, Y: FloatArray, zeta: FloatArray, cfg: MultiKTConfig,
                fixed_lambda: FloatArray | None, eligible: NDArray[np.bool_] | None,
                ) -> tuple[IntArray, NDArray[np.bool_]]:
    if fixed_lambda is None:
        return preselect(P, Y, zeta, cfg.top_k, eligible)
    cand = np.broadcast_to(np.arange(P.shape[1], dtype=np.int64), fixed_lambda.shape).copy()
    return cand, np.ones(fixed_lambda.shape, dtype=bool)


def _solve(
    Yt: FloatArray, zeta: FloatArray, cand: IntArray, usable: NDArray[np.bool_],
    v: FloatArray, diag: FloatArray, MinvY: FloatArray, MinvPc: FloatArray, rhs: FloatArray,
    cfg: MultiKTConfig, fixed_lambda: FloatArray | None, solver: LambdaSolver | None,
) -> MultiKTSolution:
    """Biases, LOO terms and the λ search from ``M⁻¹`` applied to [1, y, P] (per class).

    Shapes: Yt, zeta, v, diag, MinvY (M, n); MinvPc (M, n, k); rhs = [y, Pc] (M, n, 1 + k).
    """
    M = Yt.shape[0]
    k = cand.shape[1]
    d = v.sum(axis=1)
    h = diag - v * v / d[:, None]
    bR = np.matmul(v[:, None, :], rhs)[:, 0, :] / d[:, None]
    a = MinvY - v * bR[:, :1]
    A = MinvPc - v[:, :, None] * bR[:, None, 1:]
    b_a, b_A = bR[:, 0], bR[:, 1:]

    hmax = np.max(h, axis=1, keepdims=True)
    valid = h > 1e-14 * np.maximum(hmax, 1e-300)
    hs = np.where(valid, h, 1.0)
    r = Yt * a / hs
    R = (Yt / hs)[:, :, None] * A
    w = np.where(valid, zeta, 0.0)

    if fixed_lambda is not None:
        lam = np.asarray(fixed_lambda, dtype=np.float64)
    elif cfg.optimize_lambda:
        lam = (solver or subgradient_solver(cfg.max_iter))(r, R, w, cfg.radius)
    else:
        lam = np.zeros((M, k))
    lam = np.where(usable, lam, 0.0)
    alpha = a - np.matmul(A, lam[:, :, None])[:, :, 0]
    bias = b_a - np.sum(b_A * lam, axis=1)
    loo = np.where(valid, Yt - alpha / hs, 0.0)
    return MultiKTSolution(
        candidates=cand,
        usable=usable,
        lam=lam,
        alpha=np.ascontiguousarray(alpha.T),
        bias=bias,
        loo_loss=hinge(r, R, w, lam),
        loo_loss_zero=hinge(r, R, w, np.zeros_like(lam)),
        loo=np.ascontiguousarray(loo.T),
    )


def task_regularisation(C: float | None, priors: PriorBank) -> float:
    """The LS-SVM C of a new task: the given one, or (None) the priors' C."""
    return positive_float(priors.groups[0].C if C is None else C, "C")


class MultiKTClassifier:
    """Batch Multi-KT over a prior bank, estimator style (one model per new class).

    ``gamma`` and ``C`` None take the kernel and C of the priors (:func:`task_regularisation`).
    """

    def __init__(
        self,
        priors: PriorBank,
        gamma: float | None = None,
        C: float | None = None,
        config: MultiKTConfig | None = None,
    ) -> None:
        self.priors = priors
        self.gamma = gamma
        self.C = C
        self.config = config or MultiKTConfig()

    def fit(self, X: ArrayLike, y: ArrayLike) -> "MultiKTClassifier":
        """Select priors and fit one biased LS-SVM per class of y."""
        Xa = as_matrix(X, "X", self.priors.n_features)
        arr = np.asarray(y)
        if arr.ndim != 1 or arr.shape[0] != Xa.shape[0]:
            raise ShapeError(f"y must be a vector of {Xa.shape[0]} labels, got {arr.shape}")
        classes, y_idx = np.unique(arr, return_inverse=True)
        if classes.shape[0] < 2:
            raise ClassCountError(f"need at least two classes, got {classes.shape[0]}")
        base = self.priors.groups[0]
        self.kernel_ = base.kernel if self.gamma is None else Kernel(base.kernel.kind, self.gamma)
        self.C_ = task_regularisation(self.C, self.priors)
        Y = one_vs_all_targets(y_idx.astype(np.int64), classes.shape[0])
        P = self.priors.decision_function(Xa)
        self.solution_ = fit_multikt(
            self.kernel_(Xa), Y, P, self.C_, self.config,
            self.priors.eligible(self.config.min_prior_auc, self.config.min_prior_z),
        )
        self.classes_ = classes
        self.support_ = Xa.copy()
        return self

    @property
    def lambda_(self) -> FloatArray:
        """λ per class over all priors, shape (M, n_priors)."""
        return self.solution_.lambda_dense(self.priors.n_priors)

    def decision_function(self, X: ArrayLike) -> FloatArray:
        """``f_c(x)`` for every class and row of X, shape (m, M)."""
        Xa = as_matrix(X, "X", self.priors.n_features)
        G = self.priors.decision_function(Xa)
        prior_part = G @ self.lambda_.T
        out: FloatArray = (
            prior_part + self.kernel_(Xa, self.support_) @ self.solution_.alpha
            + self.solution_.bias
        )
        return out

    def predict(self, X: ArrayLike) -> FloatArray:
        """Predicted labels."""
        out: FloatArray = self.classes_[np.argmax(self.decision_function(X), axis=1)]
        return out
