"""The shipped task learner: Multi-KT on all task samples so far, updated exactly per sample.

Model of class c at every moment (docs/method.md section 2, without class weights)::

    f_c(x) = Σ_j λ_cj ĝ_j(x) + Σ_i α_ic k(x_i, x) + b_c

equal to :func:`~transfer_learner.multikt.fit_multikt` on all samples so far. Every class
shares the system ``M = Ω + I/C``. The learner keeps its Cholesky factor ``M = L Lᵀ``,
grown by one row per sample: ``l = L⁻¹k``, ``δ = sqrt(k(x, x) + 1/C − lᵀl)``, which is
the row a batch Cholesky computes, so the factor drifts no more than a batch one. From it:

- ``W = L⁻¹B`` with ``B = [1 | P | Y]`` (prior outputs P, ±1 labels Y): one new row
  ``w = (b − lᵀW)/δ`` per sample, the forward substitution of a batch solve;
- ``Z = M⁻¹B = L⁻ᵀW``: ``Z += t wᵀ`` and a new row ``w/δ``, with ``t = −M⁻¹k/δ`` (two
  triangular solves with L), the bordered-inverse formula;
- ``diag(M⁻¹)``: ``+= t²``, new entry ``1/δ²``.

A class that opens late adds a column to B that is −1 on the earlier samples, so its
columns of W and Z start as minus those of the ones column. Then Multi-KT runs from the
products (:func:`~transfer_learner.multikt.fit_multikt_shared`: closed-form LOO
residuals, the λ search from λ = 0 exactly as the batch solve does): O(M·n·k) per step.

Cost per sample: two packed triangular solves (O(n²)), O(n·(1 + K + M)) for W, Z and the
diagonal, in one compiled loop (:func:`~transfer_learner.factor_update.border`), the λ
search. Memory: the packed factor, 4·n² bytes (``FACTOR_BYTES_PER_N2``).
Numerical guard: ``δ² ≥ 1/C`` holds in exact arithmetic (Ω is positive semi-definite); a
computed ``δ²`` below ``(1 − SCHUR_TOL)/C`` means the factor has lost accuracy, and the
whole system is then re-factored from the samples (:meth:`HybridLearner.refactor`).
"""

# ruff: noqa: RUF002 -- maths notation of docs/method.md (X, Y, Omega, Greek)

from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import solve_triangular

from transfer_learner.errors import ConfigError
from transfer_learner.factor_update import border
from transfer_learner.kernels import Kernel
from transfer_learner.multikt import (
    MultiKTConfig,
    SharedSystem,
    fit_multikt_shared,
)
from transfer_learner.online_base import PriorTaskLearner, resize
from transfer_learner.priors import PriorBank
from transfer_learner.validation import FloatArray, IntArray, positive_float

FACTOR_BYTES_PER_N2 = 4
"""Bytes of the packed Cholesky factor per n² task samples (n(n+1)/2 float64 values)."""
MAX_TASK_SAMPLES = 20_000
"""Samples of one task at most: the factor then takes 1.6 GB (4 bytes per n²), its save
about as much again, on a machine of 23 GB (docs/performance.md; the README's "The task
learner and its limits")."""
SCHUR_TOL = 1e-6
"""Relative shortfall of a new Schur complement δ² below 1/C that triggers a re-factor."""


def _tuned_multikt() -> MultiKTConfig:
    return MultiKTConfig(radius=0.25, class_balance=False)


@dataclass(frozen=True)
class HybridConfig:
    """Options of the task learner; the defaults are the ones chosen by the experiments.

    ``C`` None means the priors' C (:func:`~transfer_learner.multikt.task_regularisation`).
    ``multikt`` is the prior selection: λ in the ball of radius 0.25 (docs/results.md), the
    negative-transfer guard on; ``class_balance`` must be False (one system for all classes).
    """

    C: float | None = None
    multikt: MultiKTConfig = field(default_factory=_tuned_multikt)

    def __post_init__(self) -> None:
        if self.C is not None:
            positive_float(self.C, "C")
        if self.multikt.class_balance:
            raise ConfigError(
                "the task learner shares one LS-SVM system between all classes, so "
                "multikt.class_balance must be False (class weights need one system per class)")


class HybridLearner(PriorTaskLearner):
    """Transfer task learner: the exact Multi-KT model of all samples so far (module docstring).

    ``learn_one`` keeps the system current in O(n²); the λ search runs when the model is
    next read (scores, λ, a prediction, a save), so a stream of samples without reads pays
    it once. Whenever it is read, the model equals (to rounding) a from-scratch
    :func:`~transfer_learner.multikt.fit_multikt` on every sample learned.
    """

    max_rows = MAX_TASK_SAMPLES

    def __init__(
        self,
        priors: PriorBank,
        config: HybridConfig | None = None,
        kernel: Kernel | None = None,
    ) -> None:
        self.config = config or HybridConfig()
        super().__init__(priors, self.config.multikt, self.config.C, kernel)
        K = priors.n_priors
        self._K = K
        self._P = np.zeros((self._cap, K))
        self._W = np.zeros((self._cap, 1 + K + self._mcap))
        self._Z = np.zeros_like(self._W)
        self._diag = np.zeros(self._cap)
        self._chol = np.zeros(self._cap * (self._cap + 1) // 2)
        self._b = np.zeros(self._mcap)
        self._lam = np.zeros((self._mcap, K))
        self._active: IntArray = np.zeros(0, dtype=np.int64)
        self._sub: PriorBank | None = None
        self._stale = False
        self.refactors = 0
        """How often the numerical guard re-factored the system (0 in every measurement)."""

    # -- storage hooks ------------------------------------------------------------
    def _grow_rows_extra(self, cap: int) -> None:
        self._P = resize(self._P, (cap, self._K))
        self._W = resize(self._W, (cap, self._W.shape[1]))
        self._Z = resize(self._Z, (cap, self._Z.shape[1]))
        self._diag = resize(self._diag, (cap,))
        self._chol = resize(self._chol, (cap * (cap + 1) // 2,))

    def _grow_cols_extra(self, mcap: int) -> None:
        cols = 1 + self._K + mcap
        self._W = resize(self._W, (self._W.shape[0], cols))
        self._Z = resize(self._Z, (self._Z.shape[0], cols))
        self._b = resize(self._b, (mcap,))
        self._lam = resize(self._lam, (mcap, self._K))

    def _open_class(self, label: str) -> int:
        """A new class: its label column of B is −1 on every earlier sample."""
        c = super()._open_class(label)
        n, col = self._n, 1 + self._K + c
        self._W[:n, col] = -self._W[:n, 0]
        self._Z[:n, col] = -self._Z[:n, 0]
        return c

    # -- inspection -----------------------------------------------------------------
    @property
    def active_priors(self) -> tuple[str, ...]:
        """Priors the model may weigh (a usable candidate of some class), in bank order."""
        return tuple(self.priors.names[int(j)] for j in self._active)

    def lambdas(self) -> tuple[tuple[str, ...], FloatArray]:
        """The Multi-KT λ of every class over :attr:`active_priors`, shape (M, n_active)."""
        self.ensure_fit()
        return self.active_priors, self._lam[: len(self._classes)][:, self._active].copy()

    def system(self) -> SharedSystem:
        """``M⁻¹`` applied to the ones, the prior outputs and the labels, and its diagonal."""
        view = self._system_view()
        return SharedSystem(view.v.copy(), view.MinvY.copy(), view.MinvP.copy(),
                            view.diag.copy())

    def _system_view(self) -> SharedSystem:
        n, K, M = self._n, self._K, len(self._classes)
        return SharedSystem(self._Z[:n, 0], self._Z[:n, 1 + K:1 + K + M], self._Z[:n, 1:1 + K],
                            self._diag[:n])

    def factor(self) -> FloatArray:
        """The Cholesky factor L of ``Ω + I/C`` (n, n), unpacked (a copy)."""
        n = self._n
        L = np.zeros((n, n))
        for i in range(n):
            off = i * (i + 1) // 2
            L[i, : i + 1] = self._chol[off : off + i + 1]
        return L

    # -- scores ---------------------------------------------------------------------
    def decision_function(self, X: FloatArray) -> FloatArray:
        """``f_c(x)`` for every row and class, shape (m, n_classes)."""
        self.ensure_fit()
        M = len(self._classes)
        out = self._expansion(X) + self._b[:M]
        if M and self._sub is not None:
            out += self._sub.decision_function(X) @ self._lam[:M][:, self._active].T
        return out

    # -- learning ---------------------------------------------------------------------
    def learn_one(self, x: FloatArray, label: str, return_prediction: bool = False) -> str | None:
        """Add one sample to the factor and the products (O(n²)); the refit is due.

        The prediction before the update (``return_prediction``) reuses the kernel row and
        prior outputs the update computes anyway.
        """
        xsq = float(x @ x)
        n, M = self._n, len(self._classes)
        krow = self._krow(x, xsq)
        g = self.priors.decision_row(x, xsq)
        pred: str | None = None
        if return_prediction and M:
            self.ensure_fit()
            f = krow @ self._A[:n, :M] + self._b[:M] + self._lam[:M] @ g
            pred = self._classes[int(np.argmax(f))]
        c = self._index.get(label)
        if c is None:
            c = self._open_class(label)
        i = self._store(x, xsq, c)
        self._P[i] = g
        brow = np.full(1 + self._K + len(self._classes), -1.0)
        brow[0] = 1.0
        brow[1 : 1 + self._K] = g
        brow[1 + self._K + c] = 1.0
        if not self._extend(krow, self.kernel.self_value(xsq) + 1.0 / self.C, brow):
            self.refactors += 1
            self.refactor()
        self._stale = True
        return pred

    def _extend(self, k: FloatArray, kappa: float, brow: FloatArray) -> bool:
        """Border the factor, W, Z and diag(M⁻¹) with sample n; False if the guard trips."""
        return bool(border(self._chol, k, kappa, brow, self._W, self._Z, self._diag,
                           self._n - 1, (1.0 - SCHUR_TOL) / self.C))

    def refactor(self) -> None:
        """Rebuild the factor, W, Z and diag(M⁻¹) from the samples by batch operations, O(n³)."""
        n, K, M = self._n, self._K, len(self._classes)
        if n == 0:
            return
        Xs = self._X[:n]
        L = np.linalg.cholesky(self.kernel(Xs) + np.eye(n) / self.C)
        B = -np.ones((n, 1 + K + M))
        B[:, 0] = 1.0
        B[:, 1 : 1 + K] = self._P[:n]
        B[np.arange(n), 1 + K + self._y[:n]] = 1.0
        W = solve_triangular(L, B, lower=True, check_finite=False)
        Linv = solve_triangular(L, np.eye(n), lower=True, check_finite=False)
        r = 1 + K + M
        self._W[:n, :r] = W
        self._Z[:n, :r] = Linv.T @ W
        self._diag[:n] = np.einsum("ji,ji->i", Linv, Linv)
        for i in range(n):
            off = i * (i + 1) // 2
            self._chol[off : off + i + 1] = L[i, : i + 1]

    def ensure_fit(self) -> None:
        """Run Multi-KT on all samples from the shared system if a sample came since (no
        n × n work: O(M·n·k) per step of the λ search)."""
        if not self._stale:
            return
        self._stale = False
        n, K, M = self._n, self._K, len(self._classes)
        Y = -np.ones((n, M))
        Y[np.arange(n), self._y[:n]] = 1.0
        sol = fit_multikt_shared(self._system_view(), Y, self._P[:n], self.config.multikt,
                                 self._eligible)
        self._A[:n, :M] = sol.alpha
        self._b[:M] = sol.bias
        self._lam[:M] = sol.lambda_dense(K)
        weighed = np.zeros(K, dtype=bool)
        weighed[sol.candidates[sol.usable]] = True
        self._set_active(np.flatnonzero(weighed))

    def _set_active(self, active: IntArray) -> None:
        if active.shape == self._active.shape and np.array_equal(active, self._active):
            return
        self._active = active
        self._sub = self.priors.subset(active) if active.shape[0] else None
