"""Online learners: the no-transfer kernel PA baseline and the paper's hybrid.

Both keep every task sample in preallocated arrays (grown by doubling) together
with a coefficient matrix ``A`` (sample x class), so a class score is one kernel row
times ``A``. One update costs one kernel row, a few small matrix-vector products
and, for the hybrid, one batched evaluation of the active priors.

Hybrid model of class c (one-vs-all by default), with σ(x) = clip(ĝ(x), -1, 1) over
the active priors and s the σ-feature scale::

    f_c(x) = Σ_j Λ_cj ĝ_j(x) + Σ_i A_ic k(x_i, x) + b_c + U_c·σ(x)

At initialisation (Multi-KT) ``Λ_c = λ_c`` (``init_phi="multikt"``, the paper's
``w_1 = Σλŵ + Σαφ``) or 0, ``A_:c = α_c`` (or 0 for ``init_phi="none"``),
``U_c = 1`` on every active prior, the same for all classes (``sigma_init="ones"``, the paper),
``λ_c`` (``"lambda"``) or 0 (``"zeros"``). A PA-I step on sample (x, y_c) with
augmented kernel ``k'(x, z) = k(x, z) + s² σ(x)·σ(z)`` then adds
``θ_c y_c`` to ``A_tc`` and ``θ_c y_c s² σ(x)`` to ``U_c``, where
``θ_c = min(η, l_c / (k(x, x) + s²‖σ(x)‖²))`` and ``l_c = max(0, 1 - y_c m_c(x))``;
the margin score ``m_c`` is ``f_c`` or, with ``init_in_margin=False``, ``f_c``
without its Multi-KT φ-part (``Λ_c·ĝ + α_c·k + b_c``).
"""

# ruff: noqa: RUF002, RUF003 -- maths notation of docs/method.md (X, Y, Omega, Greek)

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from transfer_learner.errors import ConfigError, LabelError, ModelFileError, ShapeError
from transfer_learner.kernels import Kernel
from transfer_learner.multikt import MultiKTConfig, fit_multikt
from transfer_learner.priors import PriorBank
from transfer_learner.validation import (
    FloatArray,
    IntArray,
    as_matrix,
    as_vector,
    check_label,
    positive_float,
)

MulticlassMode = Literal["ova", "crammer"]
SigmaInit = Literal["ones", "lambda", "zeros"]
InitPhi = Literal["multikt", "kernel", "none"]
MULTICLASS_MODES: tuple[MulticlassMode, ...] = ("ova", "crammer")
SIGMA_INITS: tuple[SigmaInit, ...] = ("ones", "lambda", "zeros")
INIT_PHIS: tuple[InitPhi, ...] = ("multikt", "kernel", "none")


def _check_choice(value: object, options: tuple[str, ...], name: str) -> None:
    if value not in options:
        raise ConfigError(f"{name} must be one of {options}, got {value!r}")


@dataclass(frozen=True)
class PAConfig:
    """Options of the no-transfer kernel PA-I baseline.

    ``replay_new_classes``: a class first seen at sample t gets the negative updates
    it would have received from samples 1..t-1 had it existed from the start (what a
    PA told all classes in advance does; one-vs-all only).
    """

    eta: float = 1.0
    multiclass: MulticlassMode = "ova"
    replay_new_classes: bool = True

    def __post_init__(self) -> None:
        positive_float(self.eta, "eta")
        _check_choice(self.multiclass, MULTICLASS_MODES, "multiclass")


@dataclass(frozen=True)
class HybridConfig:
    """Options of the hybrid learner (see the module docstring for the model).

    ``sigma_scale`` None means ``1/sqrt(number of σ features)``.
    ``refit_each_sample`` keeps the model equal to Multi-KT on all samples so far
    (the batch variant; no PA steps). A refit costs O(M·n³), so beyond
    ``refit_max_samples`` samples (None: never) Multi-KT is re-run only when the task
    has grown by the fraction ``refit_growth`` since the schedule's last refit, or a
    new label arrives; samples in between wait for the next refit (PA-I steps there
    cost accuracy, measured). The amortised cost per sample stays O(M·n²/growth).
    ``C`` None means the priors' C.
    """

    eta: float = 1.0
    multiclass: MulticlassMode = "ova"
    sigma_init: SigmaInit = "ones"
    sigma_scale: float | None = 1.0
    init_phi: InitPhi = "multikt"
    init_in_margin: bool = True
    refit_each_sample: bool = False
    refit_max_samples: int | None = 300
    refit_growth: float = 0.1
    C: float | None = None
    multikt: MultiKTConfig = field(default_factory=MultiKTConfig)

    def __post_init__(self) -> None:
        positive_float(self.eta, "eta")
        _check_choice(self.multiclass, MULTICLASS_MODES, "multiclass")
        _check_choice(self.sigma_init, SIGMA_INITS, "sigma_init")
        _check_choice(self.init_phi, INIT_PHIS, "init_phi")
        if self.sigma_scale is not None:
            positive_float(self.sigma_scale, "sigma_scale")
        if self.C is not None:
            positive_float(self.C, "C")
        cap = self.refit_max_samples
        if cap is not None and (isinstance(cap, bool) or not isinstance(cap, int) or cap < 1):
            raise ConfigError(f"refit_max_samples must be None or an integer >= 1, got {cap!r}")
        positive_float(self.refit_growth, "refit_growth")
        if self.refit_growth > 10.0:
            raise ConfigError(f"refit_growth must be at most 10, got {self.refit_growth!r}")

    def refit_due(self, n: int) -> bool:
        """Whether refit mode re-runs Multi-KT once the task holds n samples.

        Always up to ``refit_max_samples``; beyond, at the schedule's sample counts
        ``t_0 = refit_max_samples``, ``t_(k+1) = max(t_k + 1, ceil(t_k·(1 + growth)))``.
        Stateless, so a reloaded learner keeps the same schedule.
        """
        cap = self.refit_max_samples
        if cap is None or n <= cap:
            return True
        t = cap
        while t < n:
            t = max(t + 1, math.ceil(t * (1.0 + self.refit_growth)))
        return t == n

    def to_json(self) -> str:
        """The options as JSON (for the model file)."""
        return json.dumps(asdict(self), sort_keys=True)

    @classmethod
    def from_dict(cls, raw: dict[str, Any]) -> "HybridConfig":
        """Options from their stored form; those a format-1 file lacks keep their old meaning
        (refit at every sample, λ search without a relative tolerance)."""
        raw = dict(raw)
        mk = dict(raw.pop("multikt"))
        mk.setdefault("tol", 0.0)
        raw.setdefault("refit_max_samples", None)
        return cls(multikt=MultiKTConfig(**mk), **raw)

    @classmethod
    def from_json(cls, text: str) -> "HybridConfig":
        """Inverse of :meth:`to_json`, with a clear error for unknown content."""
        try:
            return cls.from_dict(json.loads(text))
        except (ValueError, TypeError, KeyError, AttributeError) as exc:
            raise ModelFileError(f"invalid hybrid configuration in model file: {exc}") from None


def _pa_config_json(cfg: PAConfig) -> str:
    return json.dumps(asdict(cfg), sort_keys=True)


def _pa_config_from_json(text: str) -> PAConfig:
    try:
        return PAConfig(**json.loads(text))
    except (ValueError, TypeError) as exc:
        raise ModelFileError(f"invalid PA configuration in model file: {exc}") from None


class _OnlineBase:
    """Sample store, class registry and kernel-expansion scores shared by both learners."""

    def __init__(self, kernel: Kernel, n_features: int, eta: float) -> None:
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
        self._X = _resize(self._X, (cap, self.n_features))
        self._xsq = _resize(self._xsq, (cap,))
        self._y = _resize(self._y, (cap,))
        self._A = _resize(self._A, (cap, self._mcap))
        self._grow_rows_extra(cap)
        self._cap = cap

    def _grow_cols(self, need: int) -> None:
        if need <= self._mcap:
            return
        mcap = max(need, 2 * self._mcap)
        self._A = _resize(self._A, (self._cap, mcap))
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

    def _check_x(self, x: ArrayLike) -> FloatArray:
        return as_vector(x, "x", self.n_features)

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
    def predict(self, X: ArrayLike) -> list[str]:
        """Predicted label per row of X (argmax of :meth:`decision_function`)."""
        scores = self.decision_function(X)
        return [self._classes[int(i)] for i in np.argmax(scores, axis=1)]

    def decision_function(self, X: ArrayLike) -> FloatArray:
        """Scores (m, n_classes)."""
        raise NotImplementedError

    def learn_one(self, x: ArrayLike, label: str, return_prediction: bool = False) -> str | None:
        """Learn one labelled sample; optionally return the prediction made before it."""
        raise NotImplementedError

    def partial_fit(self, X: ArrayLike, labels: Sequence[str]) -> "_OnlineBase":
        """Learn the rows of X in order (validated as a whole first)."""
        Xa = as_matrix(X, "X", self.n_features)
        if len(labels) != Xa.shape[0]:
            raise ShapeError(f"{len(labels)} labels for {Xa.shape[0]} samples")
        labs = [check_label(v) for v in labels]
        for row, lab in zip(Xa, labs, strict=True):
            self.learn_one(row, lab)
        return self

    def _base_state(self) -> dict[str, NDArray[Any]]:
        n, M = self._n, len(self._classes)
        return {
            "X": self._X[:n].copy(),
            "y": self._y[:n].copy(),
            "A": self._A[:n, :M].copy(),
            "classes": np.asarray(self._classes, dtype=np.str_).reshape(M),
            "kernel_kind": np.asarray(self.kernel.kind),
            "kernel_gamma": np.asarray(self.kernel.gamma),
        }

    def _load_base(self, state: Mapping[str, NDArray[Any]]) -> tuple[int, int]:
        X = np.asarray(state["X"], dtype=np.float64)
        y = np.asarray(state["y"], dtype=np.int64)
        A = np.asarray(state["A"], dtype=np.float64)
        classes = [str(c) for c in np.asarray(state["classes"]).ravel()]
        n, M = X.shape[0], len(classes)
        if X.ndim != 2 or X.shape[1] != self.n_features:
            raise ModelFileError(
                f"task samples have shape {X.shape}, expected (n, {self.n_features})"
            )
        if y.shape != (n,) or A.shape != (n, M):
            raise ModelFileError(
                f"task arrays disagree in shape: {n} samples, {M} classes, labels {y.shape}, "
                f"coefficients {A.shape}"
            )
        if n and (y.min() < 0 or y.max() >= M):
            raise ModelFileError("task sample labels out of range")
        if len(set(classes)) != M:
            raise ModelFileError("task class names are not unique")
        if not (np.all(np.isfinite(X)) and np.all(np.isfinite(A))):
            raise ModelFileError("task arrays contain non-finite values")
        for c in classes:
            try:
                check_label(c)
            except LabelError as exc:
                raise ModelFileError(f"invalid class name in model file: {exc}") from None
        self._grow_rows(max(n, 1))
        self._grow_cols(max(M, 1))
        self._X[:n] = X
        # Same operation as in learn_one, so a reloaded learner is bit-identical.
        self._xsq[:n] = [float(row @ row) for row in X]
        self._y[:n] = y
        self._A[:n, :M] = A
        self._n = n
        self._classes = classes
        self._index = {c: i for i, c in enumerate(classes)}
        self._counts = [int(v) for v in np.bincount(y, minlength=M)] if M else []
        return n, M


def _resize(arr: NDArray[Any], shape: tuple[int, ...]) -> NDArray[Any]:
    out = np.zeros(shape, dtype=arr.dtype)
    sl = tuple(slice(0, min(a, b)) for a, b in zip(arr.shape, shape, strict=True))
    out[sl] = arr[sl]
    return out


def _kernel_from_state(state: Mapping[str, NDArray[Any]]) -> Kernel:
    try:
        return Kernel(str(state["kernel_kind"]), float(state["kernel_gamma"]))  # type: ignore[arg-type]
    except (ValueError, TypeError) as exc:
        raise ModelFileError(f"invalid kernel in model file: {exc}") from None


class KernelPA(_OnlineBase):
    """No-transfer kernel PA-I (Crammer et al. 2006): ``f_c = Σ_i A_ic k(x_i, ·)``, from zero.

    With a linear kernel this is the primal PA-I ``w ← w + θ y x`` without intercept,
    i.e. scikit-learn's ``SGDClassifier(loss="hinge", penalty=None,
    learning_rate="pa1", eta0=η, fit_intercept=False)`` one-vs-all.
    """

    def __init__(self, kernel: Kernel, n_features: int, config: PAConfig | None = None) -> None:
        self.config = config or PAConfig()
        super().__init__(kernel, n_features, self.config.eta)

    def decision_function(self, X: ArrayLike) -> FloatArray:
        """Scores (m, n_classes); zeros before any sample."""
        Xa = as_matrix(X, "X", self.n_features)
        n, M = self._n, len(self._classes)
        if n == 0:
            return np.zeros((Xa.shape[0], M))
        out: FloatArray = self.kernel(Xa, self._X[:n]) @ self._A[:n, :M]
        return out

    def _replay(self, c: int) -> None:
        """Negative updates of a new class c from all stored samples, in their order."""
        n = self._n
        if n == 0:
            return
        Xs = self._X[:n]
        omega = self.kernel(Xs)
        diag = self.kernel.diagonal(Xs)
        col = np.zeros(n)
        for i in range(n):
            f = float(omega[i, :i] @ col[:i])
            loss = max(0.0, 1.0 + f)
            if diag[i] > 0.0 and loss > 0.0:
                col[i] = -min(self.eta, loss / float(diag[i]))
        self._A[:n, c] = col

    def learn_one(self, x: ArrayLike, label: str, return_prediction: bool = False) -> str | None:
        """One PA-I step (a new label first opens a class with a zero model)."""
        xv = self._check_x(x)
        lab = check_label(label)
        xsq = float(xv @ xv)
        pred: str | None = None
        if return_prediction and self._classes:
            s = self._krow(xv, xsq) @ self._A[: self._n, : len(self._classes)]
            pred = self._classes[int(np.argmax(s))]
        c = self._index.get(lab)
        if c is None:
            c = self._open_class(lab)
            if self.config.replay_new_classes and self.config.multiclass == "ova":
                self._replay(c)
        M = len(self._classes)
        fm = self._krow(xv, xsq) @ self._A[: self._n, :M]
        coef = self._pa_coefficients(fm, c, self.kernel.self_value(xsq), self.config.multiclass)
        i = self._store(xv, xsq, c)
        self._A[i, :M] = coef
        return pred

    def state(self) -> dict[str, NDArray[Any]]:
        """All arrays needed to restore this learner exactly."""
        out = self._base_state()
        out["config"] = np.asarray(_pa_config_json(self.config))
        out["n_features"] = np.asarray(self.n_features)
        return out

    @classmethod
    def from_state(cls, state: Mapping[str, NDArray[Any]]) -> "KernelPA":
        """Rebuild from :meth:`state` (validated)."""
        cfg = _pa_config_from_json(str(state["config"]))
        pa = cls(_kernel_from_state(state), int(state["n_features"]), cfg)
        pa._load_base(state)
        return pa


class HybridLearner(_OnlineBase):
    """The paper's online transfer learner: Multi-KT start, then PA-I on x' = (φ(x), sσ(x)).

    Multi-KT runs (lazily, when the model is next needed) on the first samples of
    the task while every sample so far opened its own class; the first repeated
    label ends that phase, after which each sample is a PA step and a new label opens
    a class whose model is Multi-KT on all samples so far.
    """

    def __init__(
        self,
        priors: PriorBank,
        config: HybridConfig | None = None,
        kernel: Kernel | None = None,
    ) -> None:
        self.config = config or HybridConfig()
        self.priors = priors
        base = priors.groups[0]
        super().__init__(kernel or base.kernel, priors.n_features, self.config.eta)
        self.C = float(self.config.C or self.config.multikt.C or base.C)
        self._active: IntArray = np.zeros(0, dtype=np.int64)
        self._sub: PriorBank | None = None
        self._G = np.zeros((self._cap, 0))
        self._Ainit = np.zeros((self._cap, self._mcap))
        self._b = np.zeros(self._mcap)
        self._L = np.zeros((self._mcap, 0))
        self._lam = np.zeros((self._mcap, 0))
        self._U = np.zeros((self._mcap, 0))
        self._init_phase = True
        self._dirty = False

    # -- storage hooks ------------------------------------------------------------
    def _grow_rows_extra(self, cap: int) -> None:
        self._G = _resize(self._G, (cap, self._G.shape[1]))
        self._Ainit = _resize(self._Ainit, (cap, self._Ainit.shape[1]))

    def _grow_cols_extra(self, mcap: int) -> None:
        self._Ainit = _resize(self._Ainit, (self._Ainit.shape[0], mcap))
        self._b = _resize(self._b, (mcap,))
        k = self._active.shape[0]
        self._L = _resize(self._L, (mcap, k))
        self._lam = _resize(self._lam, (mcap, k))
        self._U = _resize(self._U, (mcap, k))

    def _store(self, x: FloatArray, xsq: float, c: int) -> int:
        i = super()._store(x, xsq, c)
        self._Ainit[i, :] = 0.0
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
        mk = self.config.multikt
        eligible = self.priors.eligible(mk.min_prior_auc, mk.min_prior_z)
        sol = fit_multikt(self.kernel(Xs), Y, P, self.C, mk, eligible)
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
            self._L[c] = lam if cfg.init_phi == "multikt" else 0.0
            use_kernel = cfg.init_phi != "none"
            self._Ainit[:n, c] = sol.alpha[:, j] if use_kernel else 0.0
            self._A[:n, c] = self._Ainit[:n, c]
            self._b[c] = sol.bias[j] if use_kernel else 0.0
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

    def refit(self) -> None:
        """Re-run Multi-KT for every class on all samples so far (drops the PA steps)."""
        if self._n and self._classes:
            self._run_multikt(list(range(len(self._classes))), reset=True)
        self._dirty = False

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
        if self.config.init_in_margin:
            return f, f
        init = krow @ self._Ainit[:n_rows, :M] + self._b[:M] + prior
        return f, f - init

    def decision_function(self, X: ArrayLike) -> FloatArray:
        """``f_c(x)`` for every row and class, shape (m, n_classes)."""
        Xa = as_matrix(X, "X", self.n_features)
        self._ensure_init()
        n, M = self._n, len(self._classes)
        out = np.zeros((Xa.shape[0], M))
        if M == 0:
            return out
        if n:
            out += self.kernel(Xa, self._X[:n]) @ self._A[:n, :M]
        out += self._b[:M]
        if self._sub is not None:
            G = self._sub.decision_function(Xa)
            out += G @ self._L[:M].T + np.clip(G, -1.0, 1.0) @ self._U[:M].T
        return out

    # -- learning ---------------------------------------------------------------------
    def learn_one(self, x: ArrayLike, label: str, return_prediction: bool = False) -> str | None:
        """One sample: Multi-KT phase, class opening, or PA-I step (see the class docstring)."""
        xv = self._check_x(x)
        lab = check_label(label)
        xsq = float(xv @ xv)
        pred: str | None = None
        if return_prediction and self._classes:
            pred = self._classes[int(np.argmax(self.decision_function(xv[None, :])[0]))]
        c = self._index.get(lab)
        cfg = self.config
        if cfg.refit_each_sample:
            self._init_phase = False
            due = c is None or cfg.refit_due(self._n + 1)
            if not due:
                # A pending refit covers exactly the samples up to its due point, so the
                # model never depends on when it was queried.
                self._ensure_init()
            if c is None:
                c = self._open_class(lab)
            self._store(xv, xsq, c)  # zero coefficients: it waits for the next refit
            self._dirty = self._dirty or due
            return pred
        if self._init_phase:
            if c is None:
                c = self._open_class(lab)
                self._store(xv, xsq, c)
                self._dirty = True
                return pred
            self._ensure_init()
            self._init_phase = False
        skip = -1
        if c is None:
            c = self._open_class(lab)
            i = self._store(xv, xsq, c)
            self._run_multikt([c], reset=False)
            g = self._G[i].copy()
            skip = c
        else:
            g = self._prior_row(xv, xsq)
            i = self._store(xv, xsq, c)
            self._G[i] = g
        krow = self._krow(xv, xsq)
        sig = np.minimum(np.maximum(g, -1.0), 1.0)
        _, fm = self._scores_one(krow, g, sig, self._n)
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

    # -- persistence -----------------------------------------------------------------
    def state(self) -> dict[str, NDArray[Any]]:
        """All task arrays needed to restore this learner exactly (priors saved separately)."""
        self._ensure_init()
        n, M = self._n, len(self._classes)
        out = self._base_state()
        out.update(
            {
                "config": np.asarray(self.config.to_json()),
                "C": np.asarray(self.C),
                "active": self._active.copy(),
                "G": self._G[:n].copy(),
                "Ainit": self._Ainit[:n, :M].copy(),
                "b": self._b[:M].copy(),
                "L": self._L[:M].copy(),
                "lam": self._lam[:M].copy(),
                "U": self._U[:M].copy(),
                "init_phase": np.asarray(self._init_phase),
            }
        )
        return out

    @classmethod
    def from_state(cls, state: Mapping[str, NDArray[Any]], priors: PriorBank) -> "HybridLearner":
        """Rebuild from :meth:`state` and the priors it was trained with (validated)."""
        cfg = HybridConfig.from_json(str(state["config"]))
        h = cls(priors, cfg, _kernel_from_state(state))
        n, M = h._load_base(state)
        h.C = float(state["C"])
        active = np.asarray(state["active"], dtype=np.int64)
        k = active.shape[0]
        if active.ndim != 1 or (k and (active.min() < 0 or active.max() >= priors.n_priors)):
            raise ModelFileError("active prior indices out of range")
        if k and np.any(np.diff(active) <= 0):
            raise ModelFileError("active prior indices must be strictly increasing")
        shapes = {"G": (n, k), "Ainit": (n, M), "b": (M,), "L": (M, k), "lam": (M, k), "U": (M, k)}
        arrays = {}
        for key, shape in shapes.items():
            arr = np.asarray(state[key], dtype=np.float64)
            if arr.shape != shape:
                raise ModelFileError(f"task array {key} has shape {arr.shape}, expected {shape}")
            if not np.all(np.isfinite(arr)):
                raise ModelFileError(f"task array {key} contains non-finite values")
            arrays[key] = arr
        h._active = active
        h._sub = priors.subset(active) if k else None
        h._G = np.zeros((h._cap, k))
        h._G[:n] = arrays["G"]
        h._Ainit[:n, :M] = arrays["Ainit"]
        h._b[:M] = arrays["b"]
        for key in ("L", "lam", "U"):
            full = np.zeros((h._mcap, k))
            full[:M] = arrays[key]
            setattr(h, "_" + key, full)
        h._init_phase = bool(state["init_phase"])
        h._dirty = False
        return h
