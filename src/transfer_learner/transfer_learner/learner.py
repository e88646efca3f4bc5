"""The learner façade the ROS node hosts: phases, validation, and nothing else of its own.

Phases: ``collecting_priors`` (no prior models yet) → ``train_priors`` →
``priors_trained`` → ``reset_task`` → ``task``. Every public method validates its
whole request first and raises a :class:`~transfer_learner.errors.LearnerError`
subclass before changing anything; state changes are committed at the end, so a
failed call leaves the learner exactly as it was. ``model_version`` increases with
every change.
"""

# ruff: noqa: RUF002 -- maths notation of docs/method.md (X, Y, Omega, Greek)

import json
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from transfer_learner.errors import (
    ClassCountError,
    ConfigError,
    LabelError,
    LearnerError,
    ModelFileError,
    NameMismatchError,
    PhaseError,
    ShapeError,
    SizeLimitError,
    UnusableModelError,
)
from transfer_learner.kernels import Kernel
from transfer_learner.lssvm import (
    SELECTIONS,
    LSSVMGridSearch,
    LSSVMModel,
    Selection,
    chance_accuracy,
    check_cs,
    check_gammas,
)
from transfer_learner.multikt import MultiKTConfig
from transfer_learner.online import HybridConfig, HybridLearner, KernelPA, PAConfig
from transfer_learner.priors import PriorBank
from transfer_learner.standardize import METRICS, Metric, Standardizer
from transfer_learner.validation import (
    FloatArray,
    as_labels,
    as_matrix,
    as_vector,
    check_label,
    positive_float,
    positive_grid,
)

Phase = Literal["collecting_priors", "priors_trained", "task"]
CHANCE_MARGIN = 0.02
"""Priors must beat chance (max(1/K, largest class share)) by this much in selection accuracy."""
Method = Literal["hybrid", "no_transfer"]
METHODS: tuple[Method, ...] = ("hybrid", "no_transfer")


@dataclass(frozen=True)
class LearnerConfig:
    """Defaults and limits of the façade; the learning options are passed on unchanged."""

    gammas: tuple[float, ...] | None = None
    cs: tuple[float, ...] | None = None
    selection: Selection = "loo"
    n_folds: int = 5
    seed: int = 0
    method: Method = "hybrid"
    # Chosen by the experiments (docs/results.md): the prior classes' within-class metric.
    metric: Metric = "within_class"
    # Chosen by the experiments (docs/results.md): Multi-KT re-run on all samples before
    # each use, λ in the ball of radius 0.25, no class balancing (equal accuracy, one
    # shared inverse instead of one per class); HybridConfig() itself stays the paper's.
    hybrid: HybridConfig = field(
        default_factory=lambda: HybridConfig(
            refit_each_sample=True, multikt=MultiKTConfig(radius=0.25, class_balance=False)
        )
    )
    pa: PAConfig = field(default_factory=PAConfig)
    unknown_threshold: float = 0.0
    confidence_temperature: float = 1.0
    max_features: int = 4096
    max_prior_samples: int = 200_000
    max_task_samples: int = 100_000
    max_classes: int = 10_000
    max_grid: int = 100
    max_label_length: int = 256

    def __post_init__(self) -> None:
        if self.selection not in SELECTIONS:
            raise ConfigError(f"selection must be one of {SELECTIONS}, got {self.selection!r}")
        if self.method not in METHODS:
            raise ConfigError(f"method must be one of {METHODS}, got {self.method!r}")
        if self.metric not in METRICS:
            raise ConfigError(f"metric must be one of {METRICS}, got {self.metric!r}")
        if not np.isfinite(self.unknown_threshold):
            raise ConfigError("unknown_threshold must be finite")
        positive_float(self.confidence_temperature, "confidence_temperature")
        for name in ("max_features", "max_prior_samples", "max_task_samples", "max_classes",
                     "max_grid", "max_label_length"):
            v = getattr(self, name)
            if not isinstance(v, int) or v < 1:
                raise ConfigError(f"{name} must be a positive integer, got {v!r}")
        if not isinstance(self.n_folds, int) or self.n_folds < 2:
            raise ConfigError(f"n_folds must be an integer >= 2, got {self.n_folds!r}")
        for name in ("gammas", "cs"):
            grid = getattr(self, name)
            if grid is not None:
                object.__setattr__(self, name, tuple(positive_grid(grid, name).tolist()))

    def to_json(self) -> str:
        """The configuration as JSON (stored in the model file)."""
        return json.dumps(asdict(self), sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> "LearnerConfig":
        """Inverse of :meth:`to_json`."""
        try:
            raw = json.loads(text)
            raw.setdefault("metric", "standard")  # format 1 had no learned metric
            raw["hybrid"] = HybridConfig.from_dict(raw.pop("hybrid"))
            raw["pa"] = PAConfig(**raw.pop("pa"))
            for name in ("gammas", "cs"):
                if raw.get(name) is not None:
                    raw[name] = tuple(raw[name])
            return cls(**raw)
        except (ValueError, TypeError, KeyError, AttributeError) as exc:
            raise ModelFileError(f"invalid learner configuration in model file: {exc}") from None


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


class TransferLearner:
    """Prior LS-SVMs, then a transfer (hybrid) or no-transfer online task learner."""

    def __init__(self, config: LearnerConfig | None = None) -> None:
        self.config = config or LearnerConfig()
        self._names: tuple[str, ...] | None = None
        self._dim: int | None = None
        self._prior_X: FloatArray = np.zeros((0, 0))
        self._prior_labels: list[str] = []
        self._standardizer: Standardizer | None = None
        self._prior_model: LSSVMModel | None = None
        self._bank: PriorBank | None = None
        self._result: PriorTrainingResult | None = None
        self._method: Method = self.config.method
        self._task: HybridLearner | KernelPA | None = None
        self._version = 0

    # -- read-only views -------------------------------------------------------------
    @property
    def phase(self) -> Phase:
        """Current phase."""
        if self._task is not None:
            return "task"
        if self._bank is not None:
            return "priors_trained"
        return "collecting_priors"

    @property
    def model_version(self) -> int:
        """Monotonic counter, increased by every state change."""
        return self._version

    @property
    def method(self) -> Method:
        """Task method used by the next (or current) task."""
        return self._method

    @property
    def descriptor_names(self) -> tuple[str, ...] | None:
        """Names of the descriptor values, when known."""
        return self._names

    @property
    def prior_result(self) -> PriorTrainingResult | None:
        """Result of the last prior training."""
        return self._result

    @property
    def task_learner(self) -> HybridLearner | KernelPA | None:
        """The online learner of the current task (for inspection)."""
        return self._task

    def status(self) -> dict[str, Any]:
        """A JSON-friendly summary of the state."""
        task = self._task
        res = self._result
        counts: dict[str, int] = {}
        for lab in self._prior_labels:
            counts[lab] = counts.get(lab, 0) + 1
        return {
            "phase": self.phase,
            "method": self._method,
            "priors": list(res.priors) if res else [],
            "classes": list(task.classes) if task else [],
            "samples_per_class": list(task.samples_per_class) if task else [],
            "n_task_samples": task.n_samples if task else 0,
            "n_prior_samples": len(self._prior_labels),
            "prior_samples_per_class": counts,
            "descriptor_dim": self._dim or 0,
            "descriptor_names": list(self._names) if self._names else [],
            "model_version": self._version,
            "gamma": res.gamma if res else None,
            "C": res.C if res else None,
            "selection": res.selection if res else None,
            "selection_accuracy": res.selection_accuracy if res else None,
        }

    # -- validation helpers ------------------------------------------------------------
    def _check_names(
        self, names: Sequence[str] | None, d: int, adopt: bool
    ) -> tuple[str, ...] | None:
        """Validate descriptor names against the model; returns the names to keep."""
        if names is None or len(names) == 0:
            return self._names if not adopt else None
        if isinstance(names, str):
            raise NameMismatchError("names must be a sequence of strings, not one string")
        checked = tuple(check_label(n, "descriptor name") for n in names)
        if len(checked) != d:
            raise NameMismatchError(f"{len(checked)} names given for {d} values")
        if len(set(checked)) != d:
            raise NameMismatchError("descriptor names must be unique")
        if not adopt and self._names is not None and checked != self._names:
            pairs = zip(checked, self._names, strict=True)
            bad = next(i for i, (a, b) in enumerate(pairs) if a != b)
            raise NameMismatchError(
                f"descriptor name {bad} is {checked[bad]!r}, the model expects {self._names[bad]!r}"
            )
        return checked

    def _check_dim(self, d: int) -> None:
        if d > self.config.max_features:
            raise SizeLimitError(f"{d} features exceed the limit of {self.config.max_features}")

    def _task_vector(self, x: ArrayLike, names: Sequence[str] | None) -> FloatArray:
        if self._task is None or self._standardizer is None:
            raise PhaseError(f"no task is running (phase {self.phase!r}); call reset_task first")
        d = self._standardizer.n_features
        xv = as_vector(x, "descriptor", d)
        self._check_names(names, d, adopt=False)
        return self._standardizer.transform(xv)

    # -- priors ------------------------------------------------------------------------
    def add_prior_samples(
        self, X: ArrayLike, labels: Sequence[str], names: Sequence[str] | None = None
    ) -> int:
        """Collect labelled prior samples (any phase); returns the number collected."""
        Xa = as_matrix(X, "X", self._dim)
        if Xa.shape[0] == 0:
            raise ShapeError("no samples given")
        self._check_dim(Xa.shape[1])
        labs = as_labels(labels, Xa.shape[0])
        self._check_label_lengths(labs)
        total = len(self._prior_labels) + Xa.shape[0]
        if total > self.config.max_prior_samples:
            raise SizeLimitError(
                f"{total} prior samples would exceed the limit of {self.config.max_prior_samples}"
            )
        kept = self._check_names(names, Xa.shape[1], adopt=self._names is None)
        # Commit.
        if self._dim is None:
            self._dim = Xa.shape[1]
            self._prior_X = Xa.copy()
        else:
            self._prior_X = np.vstack([self._prior_X, Xa])
        if kept is not None:
            self._names = kept
        # New objects, not in-place growth: a concurrent prepare_priors sees old or new.
        self._prior_labels = self._prior_labels + labs
        self._version += 1
        return len(self._prior_labels)

    def _check_label_lengths(self, labels: Sequence[str]) -> None:
        limit = self.config.max_label_length
        for lab in labels:
            if len(lab) > limit:
                raise LabelError(f"label {lab[:20]!r}... is longer than {limit} characters")

    def prepare_priors(
        self,
        X: ArrayLike | None = None,
        labels: Sequence[str] | None = None,
        gammas: Sequence[float] | None = None,
        cs: Sequence[float] | None = None,
        selection: str | None = None,
        names: Sequence[str] | None = None,
        *,
        require_skill: bool = True,
    ) -> PreparedPriors:
        """Train prior models without installing them (no state change).

        With X None the collected prior samples are used; otherwise X and labels
        replace them when the result is committed. Priors no better than chance are
        refused unless ``require_skill`` is False (experiments that study noise priors);
        non-finite priors and priors that would not load back are always refused.
        """
        if (X is None) != (labels is None):
            raise ShapeError("give both X and labels, or neither")
        chosen = selection if selection else self.config.selection
        if chosen not in SELECTIONS:
            raise ConfigError(f"selection must be one of {SELECTIONS}, got {chosen!r}")
        sel: Selection = chosen
        grids: dict[str, tuple[float, ...] | None] = {}
        for name, grid, default in (("gammas", gammas, self.config.gammas),
                                    ("cs", cs, self.config.cs)):
            if grid is None or len(grid) == 0:
                grids[name] = default
            else:
                arr = check_gammas(grid) if name == "gammas" else check_cs(grid)
                if arr.size > self.config.max_grid:
                    raise SizeLimitError(
                        f"{name} has {arr.size} values, limit {self.config.max_grid}"
                    )
                grids[name] = tuple(arr.tolist())
        base_version = self._version
        if X is None:
            Xa = self._prior_X
            labs = list(self._prior_labels)
            if not labs:
                raise ClassCountError("no prior samples collected yet")
            if len(labs) != Xa.shape[0]:
                raise PhaseError("prior samples were being added; train again")
            Xa = Xa.copy()
            kept = self._names
            if names:
                kept = self._check_names(names, Xa.shape[1], adopt=False)
        else:
            Xa = as_matrix(X, "X")
            if Xa.shape[0] == 0:
                raise ShapeError("no samples given")
            self._check_dim(Xa.shape[1])
            if Xa.shape[0] > self.config.max_prior_samples:
                raise SizeLimitError(
                    f"{Xa.shape[0]} samples exceed the limit of {self.config.max_prior_samples}"
                )
            assert labels is not None
            labs = as_labels(labels, Xa.shape[0])
            self._check_label_lengths(labs)
            kept = self._check_names(names, Xa.shape[1], adopt=True)
        n_classes = len(set(labs))
        if n_classes < 2:
            raise ClassCountError(f"prior training needs at least two classes, got {n_classes}")
        if sel == "kfold" and Xa.shape[0] < self.config.n_folds:
            raise ClassCountError(
                f"{Xa.shape[0]} samples are too few for {self.config.n_folds}-fold CV"
            )
        standardizer = Standardizer.fit(Xa, labels=labs, metric=self.config.metric)
        Z = standardizer.transform(Xa)
        search = LSSVMGridSearch(
            gammas=grids["gammas"], cs=grids["cs"], selection=sel,
            n_folds=self.config.n_folds, random_state=self.config.seed,
        ).fit(Z, np.asarray(labs, dtype=np.str_))
        model = search.model_
        result = PriorTrainingResult(
            priors=model.classes, gamma=search.gamma_, C=search.C_,
            selection_accuracy=search.score_, n_samples=Xa.shape[0],
            selection=sel,
        )
        prepared = PreparedPriors(
            result, standardizer, model, Xa, tuple(labs), kept, X is None, base_version
        )
        self._check_usable(prepared, require_skill)
        return prepared

    def _check_usable(self, prepared: PreparedPriors, require_skill: bool = True) -> None:
        """Refuse priors no better than chance, non-finite ones, and any that would not load.

        The load check is the store's own: the state a save would write (to_state, the
        metadata through JSON) rebuilt by from_state, in memory. So trained means loadable.
        """
        res = prepared.result
        kept = ("the previous priors are kept" if self._bank is not None
                else "no priors were installed")
        what = f"gamma={res.gamma:.4g}, C={res.C:.4g}"
        m = prepared.model
        parts = [m.alpha, m.bias] + [a for a in (m.loo_auc, m.loo_auc_z) if a is not None]
        if not all(np.isfinite(a).all() for a in parts):
            raise UnusableModelError(
                f"training with {what} gave non-finite model coefficients (a numerically "
                f"singular system): choose other gammas/cs; {kept}"
            )
        classes, y_idx = np.unique(np.asarray(prepared.labels, dtype=np.str_),
                                   return_inverse=True)
        k = int(classes.shape[0])
        chance = chance_accuracy(y_idx.astype(np.int64), k)
        if require_skill and not res.selection_accuracy > chance + CHANCE_MARGIN:
            basis = "1/K" if chance <= 1.0 / k + 1e-12 else "the largest class's share"
            raise UnusableModelError(
                f"priors reach {res.selection} accuracy {res.selection_accuracy:.2f} (best "
                f"{what}), no better than chance ({chance:.2f}, {basis}) for {k} classes: check "
                f"the labels and the features (constant or mislabelled?) and the gammas/cs "
                f"grids; {kept}"
            )
        candidate = TransferLearner(self.config)
        candidate._install(prepared)
        arrays, meta = candidate.to_state()
        try:
            TransferLearner.from_state(arrays, json.loads(json.dumps(meta, sort_keys=True)))
        except LearnerError as exc:
            raise UnusableModelError(
                f"the trained priors ({what}) would not load back from a saved model "
                f"({exc}); {kept}"
            ) from None

    def commit_priors(self, prepared: PreparedPriors) -> PriorTrainingResult:
        """Install prepared priors; ends any task. Refused if the collected samples changed."""
        if prepared.from_collected and prepared.base_version != self._version:
            raise PhaseError(
                "the learner changed while the priors were being trained; train again"
            )
        self._install(prepared)
        self._version += 1
        return prepared.result

    def _install(self, prepared: PreparedPriors) -> None:
        """Take the prepared priors as the state (no task); the version is the caller's."""
        self._prior_X = prepared.X
        self._prior_labels = list(prepared.labels)
        self._dim = prepared.X.shape[1]
        self._names = prepared.names
        self._standardizer = prepared.standardizer
        self._prior_model = prepared.model
        self._bank = PriorBank([prepared.model])
        self._result = prepared.result
        self._task = None

    def train_priors(
        self,
        X: ArrayLike | None = None,
        labels: Sequence[str] | None = None,
        gammas: Sequence[float] | None = None,
        cs: Sequence[float] | None = None,
        selection: str | None = None,
        names: Sequence[str] | None = None,
    ) -> PriorTrainingResult:
        """Fit the prior LS-SVMs ((γ, C) by LOO or k-fold) and install them."""
        return self.commit_priors(self.prepare_priors(X, labels, gammas, cs, selection, names))

    # -- task --------------------------------------------------------------------------
    def reset_task(self, method: str | None = None) -> None:
        """Start a new, empty task on the current priors (method None/"" keeps the current)."""
        chosen = method if method else self._method
        if chosen not in METHODS:
            raise ConfigError(f"method must be one of {METHODS}, got {chosen!r}")
        m: Method = chosen
        if self._bank is None or self._prior_model is None:
            raise PhaseError(f"no prior models (phase {self.phase!r}); call train_priors first")
        task: HybridLearner | KernelPA
        if m == "hybrid":
            task = HybridLearner(self._bank, self.config.hybrid)
        else:
            task = KernelPA(self._prior_model.kernel, self._prior_model.n_features, self.config.pa)
        self._method = m
        self._task = task
        self._version += 1

    def add_sample(
        self, x: ArrayLike, label: str, names: Sequence[str] | None = None
    ) -> AddSampleResult:
        """Learn one labelled task sample; returns the prediction made before the update.

        ``predicted_label`` is empty when no class existed yet.
        """
        z = self._task_vector(x, names)
        lab = check_label(label, "label", self.config.max_label_length)
        task = self._task
        assert task is not None
        new_class = lab not in task.classes
        if task.n_samples >= self.config.max_task_samples:
            raise SizeLimitError(f"the task already holds {task.n_samples} samples (the limit)")
        if new_class and task.n_classes >= self.config.max_classes:
            raise SizeLimitError(f"the task already has {task.n_classes} classes (the limit)")
        pred = task.learn_one(z, lab, return_prediction=True) or ""
        self._version += 1
        return AddSampleResult(pred, pred == lab, new_class, task.n_samples)

    def classify(self, x: ArrayLike, names: Sequence[str] | None = None) -> Classification:
        """Classify one descriptor with the task model (no state change)."""
        z = self._task_vector(x, names)
        task = self._task
        assert task is not None
        if task.n_classes == 0:
            raise ClassCountError("the task has no classes yet; add a labelled sample first")
        scores = task.decision_function(z[None, :])[0]
        win = int(np.argmax(scores))
        t = self.config.confidence_temperature
        e = np.exp((scores - scores[win]) / t)
        confidence = float(1.0 / np.sum(e))
        priors: tuple[str, ...] = ()
        weights: tuple[float, ...] = ()
        if isinstance(task, HybridLearner):
            priors, lam = task.lambdas()
            weights = tuple(float(v) for v in lam[win])
        return Classification(
            label=task.classes[win],
            classes=task.classes,
            scores=tuple(float(s) for s in scores),
            confidence=confidence,
            unknown=bool(scores[win] < self.config.unknown_threshold),
            priors=priors,
            prior_weights=weights,
        )

    # -- persistence -------------------------------------------------------------------
    def save(self, directory: str | Path) -> Path:
        """Write the whole state to ``directory`` atomically; returns the manifest path."""
        from transfer_learner.store import save_learner

        return save_learner(self, directory)

    def load(self, directory: str | Path) -> None:
        """Replace the learned state with a saved one; on any error nothing changes.

        The live :attr:`config` (limits, thresholds, defaults for new tasks) is kept;
        the saved task keeps the options it was created with. ``model_version`` is
        the saved one in a fresh learner, and never decreases otherwise.
        """
        from transfer_learner.store import load_learner

        self.adopt(load_learner(directory))

    def adopt(self, fresh: "TransferLearner") -> None:
        """Take over the learned state of ``fresh`` (e.g. one :func:`load_learner` built).

        The swap half of :meth:`load`: a caller can read and validate files without its
        lock and swap under it. The live config and the version rule of :meth:`load` apply.
        """
        version = fresh._version if self._version == 0 else max(fresh._version, self._version + 1)
        config = self.config
        self.__dict__.update(fresh.__dict__)
        self.config = config
        self._version = version

    def to_state(self) -> tuple[dict[str, NDArray[Any]], dict[str, Any]]:
        """(arrays, metadata) describing the whole state, for the model store."""
        arrays: dict[str, NDArray[Any]] = {
            "prior.X": self._prior_X.copy(),
            "prior.labels": np.asarray(self._prior_labels, dtype=np.str_).reshape(-1),
        }
        meta: dict[str, Any] = {
            "config": self.config.to_json(),
            "method": self._method,
            "model_version": self._version,
            "names": list(self._names) if self._names is not None else None,
            "dim": self._dim,
            "has_priors": self._bank is not None,
            "task": None,
        }
        if self._bank is not None:
            assert self._standardizer is not None
            assert self._prior_model is not None
            assert self._result is not None
            m = self._prior_model
            arrays.update({
                "standardizer.mean": self._standardizer.mean,
                "standardizer.scale": self._standardizer.scale,
                **({} if self._standardizer.projection is None else
                   {"standardizer.projection": self._standardizer.projection}),
                "priors.support": m.support,
                "priors.alpha": m.alpha,
                "priors.bias": m.bias,
                "priors.classes": np.asarray(m.classes, dtype=np.str_),
            })
            if m.loo_auc is not None and m.loo_auc_z is not None:
                arrays["priors.loo_auc"] = m.loo_auc
                arrays["priors.loo_auc_z"] = m.loo_auc_z
            meta["priors"] = {
                "kernel": m.kernel.kind, "gamma": m.kernel.gamma, "C": m.C,
                "result": asdict(self._result),
            }
        if self._task is not None:
            meta["task"] = "hybrid" if isinstance(self._task, HybridLearner) else "no_transfer"
            for k, v in self._task.state().items():
                arrays["task." + k] = v
        return arrays, meta

    @classmethod
    def from_state(
        cls, arrays: dict[str, NDArray[Any]], meta: dict[str, Any]
    ) -> "TransferLearner":
        """Rebuild a learner from :meth:`to_state` output, validating every piece."""
        try:
            return cls._from_state(arrays, meta)
        except ModelFileError:
            raise
        except KeyError as exc:
            raise ModelFileError(f"model state lacks the member or field {exc}") from None
        except (ValueError, TypeError, IndexError, AttributeError) as exc:
            raise ModelFileError(
                f"model state is inconsistent: {type(exc).__name__}: {exc}"
            ) from None

    @classmethod
    def _from_state(
        cls, arrays: dict[str, NDArray[Any]], meta: dict[str, Any]
    ) -> "TransferLearner":
        learner = cls(LearnerConfig.from_json(meta["config"]))
        if meta["method"] not in METHODS:
            raise ModelFileError(f"unknown method {meta['method']!r}")
        learner._method = meta["method"]
        learner._version = int(meta["model_version"])
        dim = meta["dim"]
        learner._dim = None if dim is None else int(dim)
        names = meta["names"]
        prior_X = np.asarray(arrays["prior.X"], dtype=np.float64)
        labels = [str(v) for v in arrays["prior.labels"]]
        if prior_X.ndim != 2 or prior_X.shape[0] != len(labels):
            raise ModelFileError("prior samples and labels disagree in size")
        if labels and (learner._dim is None or prior_X.shape[1] != learner._dim):
            raise ModelFileError("prior samples have the wrong dimension")
        if not np.all(np.isfinite(prior_X)):
            raise ModelFileError("prior samples contain non-finite values")
        for lab in labels:
            check_label(lab)
        learner._prior_X = prior_X
        learner._prior_labels = labels
        if names is not None:
            learner._names = tuple(check_label(str(n), "descriptor name") for n in names)
            if learner._dim is None or len(learner._names) != learner._dim:
                raise ModelFileError("descriptor names do not match the dimension")
        if meta["has_priors"]:
            p = meta["priors"]
            kernel = Kernel(p["kernel"], float(p["gamma"]))
            classes = tuple(str(c) for c in arrays["priors.classes"])
            support = _finite(arrays["priors.support"], "priors.support")
            auc = arrays.get("priors.loo_auc")
            auc_z = arrays.get("priors.loo_auc_z")
            if (auc is None) != (auc_z is None):
                raise ModelFileError("priors.loo_auc and priors.loo_auc_z come together")
            model = LSSVMModel(
                kernel, float(p["C"]), support,
                _finite(arrays["priors.alpha"], "priors.alpha"),
                _finite(arrays["priors.bias"], "priors.bias"), classes,
                None if auc is None else _finite(auc, "priors.loo_auc"),
                None if auc_z is None else _finite(auc_z, "priors.loo_auc_z"),
            )
            projection = arrays.get("standardizer.projection")
            if (learner.config.metric == "standard") != (projection is None):
                raise ModelFileError(
                    f"the model's metric {learner.config.metric!r} disagrees with its "
                    f"standardiser ({'no' if projection is None else 'a'} projection stored)"
                )
            std = Standardizer(arrays["standardizer.mean"], arrays["standardizer.scale"],
                               None if projection is None else
                               _finite(projection, "standardizer.projection"))
            if std.n_features != model.n_features or (
                learner._dim is not None and learner._dim != model.n_features
            ):
                raise ModelFileError("standardizer and priors disagree on the dimension")
            learner._dim = model.n_features
            r = dict(p["result"])
            r["priors"] = tuple(r["priors"])
            learner._result = PriorTrainingResult(**r)
            if learner._result.priors != classes:
                raise ModelFileError("prior names disagree with the prior models")
            learner._standardizer = std
            learner._prior_model = model
            learner._bank = PriorBank([model])
        task = meta["task"]
        if task is not None:
            if learner._bank is None or learner._prior_model is None:
                raise ModelFileError("a task is stored without prior models")
            state = {k[5:]: v for k, v in arrays.items() if k.startswith("task.")}
            if task == "hybrid":
                learner._task = HybridLearner.from_state(state, learner._bank)
            elif task == "no_transfer":
                learner._task = KernelPA.from_state(state)
            else:
                raise ModelFileError(f"unknown task kind {task!r}")
            if learner._task.n_features != learner._prior_model.n_features:
                raise ModelFileError("task and priors disagree on the dimension")
        return learner


def _finite(arr: NDArray[Any], name: str) -> FloatArray:
    out = np.asarray(arr, dtype=np.float64)
    if not np.all(np.isfinite(out)):
        raise ModelFileError(f"{name} contains non-finite values")
    return out
