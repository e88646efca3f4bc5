"""The paper's hybrid online transfer learner (docs/method.md section 3), for the experiments.

Multi-KT starts the model on the first sample of each class, then every sample is a PA-I
step on x' = (φ(x), sσ(x)) with σ(x) = clip(ĝ(x), -1, 1) over the active priors::

    f_c(x) = Σ_j Λ_cj ĝ_j(x) + Σ_i A_ic k(x_i, x) + b_c + U_c·σ(x)

At initialisation ``Λ_c = λ_c`` (the paper's ``w_1 = Σλŵ + Σαφ``), ``A_:c = α_c`` and
``U_c = 1`` on every active prior (``sigma_init="ones"``, the paper), ``λ_c`` (``"lambda"``)
or 0 (``"zeros"``). A PA-I step on sample (x, y_c) with augmented kernel
``k'(x, z) = k(x, z) + s² σ(x)·σ(z)`` adds ``θ_c y_c`` to ``A_tc`` and ``θ_c y_c s² σ(x)`` to
``U_c``, where ``θ_c = min(η, l_c / (k(x, x) + s²‖σ(x)‖²))``, ``l_c = max(0, 1 - y_c f_c(x))``.
A label first seen after the Multi-KT phase opens a class whose model is Multi-KT on all
samples so far. The results compare the library's learner against this one
(docs/results.md); the library ships :class:`transfer_learner.hybrid.HybridLearner`.
"""

# ruff: noqa: RUF002, RUF003 -- maths notation of docs/method.md (X, Y, Omega, Greek)

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from transfer_learner.multikt import MultiKTConfig, fit_multikt
from transfer_learner.online_base import (
    MULTICLASS_MODES,
    MulticlassMode,
    PriorTaskLearner,
    check_choice,
    resize,
)
from transfer_learner.priors import PriorBank
from transfer_learner.validation import FloatArray, IntArray, positive_float

SigmaInit = Literal["ones", "lambda", "zeros"]
SIGMA_INITS: tuple[SigmaInit, ...] = ("ones", "lambda", "zeros")


@dataclass(frozen=True)
class PaperConfig:
    """Options of the paper's hybrid; the defaults are the paper's (method.md section 3).

    ``sigma_scale`` None means ``1/sqrt(number of σ features)``; ``C`` None the priors' C
    (:func:`~transfer_learner.multikt.task_regularisation`).
    """

    eta: float = 1.0
    multiclass: MulticlassMode = "ova"
    sigma_init: SigmaInit = "ones"
    sigma_scale: float | None = 1.0
    C: float | None = None
    multikt: MultiKTConfig = field(default_factory=MultiKTConfig)

    def __post_init__(self) -> None:
        positive_float(self.eta, "eta")
        check_choice(self.multiclass, MULTICLASS_MODES, "multiclass")
        check_choice(self.sigma_init, SIGMA_INITS, "sigma_init")
        if self.sigma_scale is not None:
            positive_float(self.sigma_scale, "sigma_scale")
        if self.C is not None:
            positive_float(self.C, "C")


class PaperHybrid(PriorTaskLearner):
    """The paper's online transfer learner: Multi-KT start, then PA-I on x' = (φ(x), sσ(x)).

    Multi-KT runs (lazily, when the model is next needed) on the first samples of
    the task while every sample so far opened its own class; the first repeated
    label ends that phase, after which each sample is a PA step and a new label opens
    a class whose model is Multi-KT on all samples so far. The kernel is the priors'.
    """

    def __init__(self, priors: PriorBank, config: PaperConfig | None = None) -> None:
        self.config = config or PaperConfig()
        super().__init__(priors, self.config.multikt, self.config.C, eta=self.config.eta)
        self._active: IntArray = np.zeros(0, dtype=np.int64)
        self._sub: PriorBank | None = None
        self._G = np.zeros((self._cap, 0))
        self._b = np.zeros(self._mcap)
        self._L = np.zeros((self._mcap, 0))
        self._lam = np.zeros((self._mcap, 0))
        self._U = np.zeros((self._mcap, 0))
        self._init_phase = True
        self._dirty = False

    # -- storage hooks ------------------------------------------------------------
    def _grow_rows_extra(self, cap: int) -> None:
        self._G = resize(self._G, (cap, self._G.shape[1]))

    def _grow_cols_extra(self, mcap: int) -> None:
        self._b = resize(self._b, (mcap,))
        k = self._active.shape[0]
        self._L = resize(self._L, (mcap, k))
        self._lam = resize(self._lam, (mcap, k))
        self._U = resize(self._U, (mcap, k))

    def _store(self, x: FloatArray, xsq: float, c: int) -> int:
        i = super()._store(x, xsq, c)
        self._G[i, :] = 0.0
        return i

    # -- inspection -----------------------------------------------------------------
    @property
    def active_priors(self) -> tuple[str, ...]:
        """Priors whose outputs the model uses (candidates of any class), in bank order."""
        return tuple(self.priors.names[int(j)] for j in self._active)

    @property
    def in_init_phase(self) -> bool:
        """True while every sample so far was the first of its class (Multi-KT phase)."""
        return self._init_phase

    def lambdas(self) -> tuple[tuple[str, ...], FloatArray]:
        """The Multi-KT λ of every class over :attr:`active_priors`, shape (M, n_active)."""
        self._ensure_init()
        return self.active_priors, self._lam[: len(self._classes)].copy()

    def sigma_scale(self) -> float:
        """The σ-feature scale s in use."""
        if self.config.sigma_scale is not None:
            return float(self.config.sigma_scale)
        return 1.0 / float(np.sqrt(max(1, self._active.shape[0])))

    # -- Multi-KT -------------------------------------------------------------------
    def _set_active(self, active: IntArray, P: FloatArray) -> None:
        """Switch to a new active prior set, remapping per-class columns, with P (n, K_all)."""
        old = self._active
        if active.shape == old.shape and np.array_equal(active, old):
            return
        pos = np.searchsorted(active, old)
        k = active.shape[0]
        for name in ("_L", "_lam", "_U"):
            cur = getattr(self, name)
            # σ weights start at one on every active prior, for every class ("ones"), so
            # a prior that joins later does not favour the class it was selected for.
            fill = 1.0 if name == "_U" and self.config.sigma_init == "ones" else 0.0
            new = np.full((self._mcap, k), fill)
            if old.shape[0]:
                new[:, pos] = cur
            setattr(self, name, new)
        self._active = active
        self._sub = self.priors.subset(active) if k else None
        n = self._n
        self._G = np.zeros((self._cap, k))
        self._G[:n] = P[:, active]

    def _run_multikt(self, cls_idx: Sequence[int], reset: bool) -> None:
        """Multi-KT for the given classes on all stored samples; install their models."""
        n = self._n
        Xs = self._X[:n]
        P = self.priors.decision_function(Xs)
        Y = -np.ones((n, len(cls_idx)))
        for j, c in enumerate(cls_idx):
            Y[self._y[:n] == c, j] = 1.0
        sol = fit_multikt(self.kernel(Xs), Y, P, self.C, self.config.multikt, self._eligible)
        union = np.unique(sol.candidates[sol.usable])
        active = union if reset else np.union1d(self._active, union)
        if reset:
            self._active = np.zeros(0, dtype=np.int64)
            self._L = np.zeros((self._mcap, 0))
            self._lam = np.zeros((self._mcap, 0))
            self._U = np.zeros((self._mcap, 0))
        self._set_active(active.astype(np.int64), P)
        self._G[:n] = P[:, self._active]
        cfg = self.config
        for j, c in enumerate(cls_idx):
            own = sol.candidates[j][sol.usable[j]]
            pos = np.searchsorted(self._active, own)
            lam = np.zeros(self._active.shape[0])
            lam[pos] = sol.lam[j][sol.usable[j]]
            self._lam[c] = lam
            self._L[c] = lam
            self._A[:n, c] = sol.alpha[:, j]
            self._b[c] = sol.bias[j]
            # "ones": the paper's w_σ = 1 over the whole σ vector, the same for every class
            # (ones on each class's own candidates only would add a different sum of prior
            # outputs to each class's score whenever pre-selection picks different priors).
            if cfg.sigma_init == "ones":
                u = np.ones(self._active.shape[0])
            elif cfg.sigma_init == "lambda":
                u = lam.copy()
            else:
                u = np.zeros(self._active.shape[0])
            self._U[c] = u

    def _ensure_init(self) -> None:
        if self._dirty:
            self._dirty = False
            if self._n and self._classes:
                self._run_multikt(list(range(len(self._classes))), reset=True)

    # -- scores -----------------------------------------------------------------------
    def _prior_row(self, x: FloatArray, xsq: float) -> FloatArray:
        if self._sub is None:
            return np.zeros(0)
        return self._sub.decision_row(x, xsq)

    def _scores_one(
        self, krow: FloatArray, g: FloatArray, sig: FloatArray, n_rows: int
    ) -> tuple[FloatArray, FloatArray]:
        """(full scores f, margin scores m) of one sample, over the first n_rows samples."""
        M = len(self._classes)
        kern = krow @ self._A[:n_rows, :M]
        prior = self._L[:M] @ g
        f = kern + self._b[:M] + prior + self._U[:M] @ sig
        return f, f

    def _predict_one(self, x: FloatArray, xsq: float) -> str:
        """Label of the highest full score of one sample (the model brought up to date)."""
        self._ensure_init()
        g = self._prior_row(x, xsq)
        f, _ = self._scores_one(self._krow(x, xsq), g, np.clip(g, -1.0, 1.0), self._n)
        return self._classes[int(np.argmax(f))]

    def decision_function(self, X: FloatArray) -> FloatArray:
        """``f_c(x)`` for every row and class, shape (m, n_classes)."""
        self._ensure_init()
        M = len(self._classes)
        out = self._expansion(X) + self._b[:M]
        if M and self._sub is not None:
            G = self._sub.decision_function(X)
            out += G @ self._L[:M].T + np.clip(G, -1.0, 1.0) @ self._U[:M].T
        return out

    # -- learning ---------------------------------------------------------------------
    def learn_one(self, x: FloatArray, label: str, return_prediction: bool = False) -> str | None:
        """One sample: Multi-KT phase, class opening, or PA-I step (see the class docstring).

        The prediction before the update (``return_prediction``) is, for a PA step, the
        argmax of the full scores the step computes anyway; otherwise one score row.
        """
        xsq = float(x @ x)
        c = self._index.get(label)
        cfg = self.config
        pa_step = c is not None
        pred: str | None = None
        if return_prediction and self._classes and not pa_step:
            pred = self._predict_one(x, xsq)
        if self._init_phase:
            if c is None:
                c = self._open_class(label)
                self._store(x, xsq, c)
                self._dirty = True
                return pred
            self._ensure_init()
            self._init_phase = False
        skip = -1
        if c is None:
            c = self._open_class(label)
            i = self._store(x, xsq, c)
            self._run_multikt([c], reset=False)
            g = self._G[i].copy()
            skip = c
        else:
            g = self._prior_row(x, xsq)
            i = self._store(x, xsq, c)
            self._G[i] = g
        krow = self._krow(x, xsq)
        sig = np.minimum(np.maximum(g, -1.0), 1.0)
        f, fm = self._scores_one(krow, g, sig, self._n)
        if return_prediction and pa_step:
            pred = self._classes[int(np.argmax(f))]  # the new row's coefficients are still 0
        s = self.sigma_scale()
        norm2 = self.kernel.self_value(xsq) + s * s * float(sig @ sig)
        if cfg.multiclass != "ova":
            skip = -1
        coef = self._pa_coefficients(fm, c, norm2, cfg.multiclass, skip)
        M = len(self._classes)
        self._A[i, :M] += coef
        if sig.shape[0]:
            self._U[:M] += (s * s) * coef[:, None] * sig[None, :]
        return pred


class BatchMultiKT(PriorTaskLearner):
    """Multi-KT re-solved from scratch on all samples so far whenever it is read (O(n³)).

    The experiments' batch references with class weights (``refit_each_sample``: the paper's
    Multi-KT, class-balanced, radius 1), which the library's exact online learner cannot keep
    current (class weights change every sample's entry of the system). Without class weights
    this is the batch solve :class:`transfer_learner.hybrid.HybridLearner` equals.
    """

    def __init__(self, priors: PriorBank, multikt: MultiKTConfig, C: float | None = None) -> None:
        self.multikt = multikt
        super().__init__(priors, multikt, C)
        self._bias = np.zeros(0)
        self._lam = np.zeros((0, priors.n_priors))
        self._stale = False

    def decision_function(self, X: FloatArray) -> FloatArray:
        """``f_c(x)`` for every row and class, shape (m, n_classes)."""
        self._refit()
        if not self._classes:
            return np.zeros((X.shape[0], 0))
        out: FloatArray = (self._expansion(X) + self._bias
                           + self.priors.decision_function(X) @ self._lam.T)
        return out

    def learn_one(self, x: FloatArray, label: str, return_prediction: bool = False) -> str | None:
        """Store the sample; Multi-KT is re-solved on every sample when next read."""
        pred = self.predict(x[None, :])[0] if return_prediction and self._classes else None
        c = self._index.get(label)
        if c is None:
            c = self._open_class(label)
        self._store(x, float(x @ x), c)
        self._stale = True
        return pred

    def _refit(self) -> None:
        if not self._stale:
            return
        self._stale = False
        n, M = self._n, len(self._classes)
        Xs = self._X[:n]
        Y = -np.ones((n, M))
        Y[np.arange(n), self._y[:n]] = 1.0
        sol = fit_multikt(self.kernel(Xs), Y, self.priors.decision_function(Xs), self.C,
                          self.multikt, self._eligible)
        self._A[:n, :M] = sol.alpha
        self._bias = sol.bias
        self._lam = sol.lambda_dense(self.priors.n_priors)
