"""The learner façade the ROS node hosts: phases, validation, and nothing else of its own.

Phases: ``collecting_priors`` (no prior models yet) → ``train_priors`` →
``priors_trained`` → ``reset_task`` → ``task``. Every public method validates its
whole request first and raises a :class:`~transfer_learner.errors.LearnerError`
subclass before changing anything; state changes are committed at the end, so a
failed call leaves the learner exactly as it was. ``model_version`` increases with
every change.
"""

# ruff: noqa: RUF002 -- maths notation of docs/method.md (X, Y, Omega, Greek)

from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from transfer_learner import codec, store
from transfer_learner.errors import (
    ClassCountError,
    ConfigError,
    LabelError,
    LearnerError,
    NameMismatchError,
    PhaseError,
    ShapeError,
    SizeLimitError,
    UnusableModelError,
)
from transfer_learner.hybrid import HybridLearner
from transfer_learner.lssvm import LSSVMModel, Progress
from transfer_learner.novelty import unknown_score
from transfer_learner.pa import KernelPA
from transfer_learner.prior_training import PriorSearch, check_skill, fit_priors
from transfer_learner.priors import PriorBank
from transfer_learner.results import AddSampleResult, Classification, PreparedPriors
from transfer_learner.settings import (
    MAX_CLASSES,
    MAX_LABEL_LENGTH,
    MAX_PRIOR_SAMPLES,
    MAX_TASK_SAMPLES,
    METHODS,
    LearnerConfig,
    Method,
)
from transfer_learner.standardize import Metric, Standardizer
from transfer_learner.state import LearnerState, Priors, PriorTrainingResult, TaskLearner
from transfer_learner.validation import (
    FloatArray,
    as_labels,
    as_matrix,
    as_vector,
    check_label,
)

__all__ = ["AddSampleResult", "Classification", "LearnerConfig", "PreparedPriors", "PriorSearch",
           "PriorTrainingResult", "TransferLearner"]

Phase = Literal["collecting_priors", "priors_trained", "task"]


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
        self._task: TaskLearner | None = None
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
    def task_learner(self) -> TaskLearner | None:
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
        if total > MAX_PRIOR_SAMPLES:
            raise SizeLimitError(
                f"{total} prior samples would exceed the limit of {MAX_PRIOR_SAMPLES}"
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
        limit = MAX_LABEL_LENGTH
        for lab in labels:
            if len(lab) > limit:
                raise LabelError(f"label {lab[:20]!r}... is longer than {limit} characters")

    def prepare_priors(
        self,
        X: ArrayLike | None = None,
        labels: Sequence[str] | None = None,
        *,
        names: Sequence[str] | None = None,
        search: PriorSearch | None = None,
        require_skill: bool = True,
        progress: Progress | None = None,
    ) -> PreparedPriors:
        """Train prior models without installing them (no state change).

        ``search`` holds the (gamma, C) grids and the selection rule (None: the defaults).
        ``progress`` follows the (gamma, C) search (LSSVMGridSearch.fit); an exception it
        raises (a cancel) ends the training with nothing changed.

        With X None the collected prior samples are used; otherwise X and labels
        replace them when the result is committed. Priors no better than chance are
        refused unless ``require_skill`` is False (experiments that study noise priors);
        non-finite priors and priors that would not load back are always refused.
        """
        if (X is None) != (labels is None):
            raise ShapeError("give both X and labels, or neither")
        search = search or PriorSearch()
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
            if Xa.shape[0] > MAX_PRIOR_SAMPLES:
                raise SizeLimitError(
                    f"{Xa.shape[0]} samples exceed the limit of {MAX_PRIOR_SAMPLES}"
                )
            assert labels is not None
            labs = as_labels(labels, Xa.shape[0])
            self._check_label_lengths(labs)
            kept = self._check_names(names, Xa.shape[1], adopt=True)
        standardizer, model, result = fit_priors(
            Xa, labs, self.config.metric, search.rule(self.config.selection),
            search, progress)
        prepared = PreparedPriors(
            result, standardizer, model, Xa, tuple(labs), kept, X is None, base_version
        )
        self._check_usable(prepared, require_skill)
        return prepared

    def _check_usable(self, prepared: PreparedPriors, require_skill: bool = True) -> None:
        """Refuse priors no better than chance, non-finite ones, and any that would not load.

        The load check is the store's own: the state a save would write, encoded and
        decoded in memory (:func:`~transfer_learner.codec.round_trip`). So trained means
        loadable.
        """
        res = prepared.result
        kept = ("the previous priors are kept" if self._bank is not None
                else "no priors were installed")
        check_skill(prepared.model, res, prepared.labels, require_skill, kept)
        candidate = TransferLearner(self.config)
        candidate._install(prepared)
        try:
            codec.round_trip(candidate.snapshot())
        except LearnerError as exc:
            raise UnusableModelError(
                f"the trained priors (gamma={res.gamma:.4g}, C={res.C:.4g}) would not load "
                f"back from a saved model ({exc}); {kept}"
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
        search = PriorSearch(gammas, cs, selection)
        return self.commit_priors(self.prepare_priors(X, labels, names=names, search=search))

    # -- task --------------------------------------------------------------------------
    def reset_task(self, method: str | None = None) -> None:
        """Start a new, empty task on the current priors (method None/"" keeps the current)."""
        chosen = method if method else self._method
        if chosen not in METHODS:
            raise ConfigError(f"method must be one of {METHODS}, got {chosen!r}")
        m: Method = chosen
        if self._bank is None or self._prior_model is None:
            raise PhaseError(f"no prior models (phase {self.phase!r}); call train_priors first")
        task: TaskLearner
        if m == "hybrid":
            task = HybridLearner(self._bank, self.config.hybrid)
        else:
            task = KernelPA(self._prior_model.kernel, self._prior_model.n_features)
        self._method = m
        self._task = task
        self._version += 1

    def add_sample(
        self, x: ArrayLike, label: str, names: Sequence[str] | None = None, *,
        predict: bool = True,
    ) -> AddSampleResult:
        """Learn one labelled task sample; returns the prediction made before the update.

        ``predicted_label`` is empty when no class existed yet, and (with ``was_correct``
        False) when ``predict`` is False: a caller that does not need the prediction (the
        node's topic learning) saves computing it.
        """
        z = self._task_vector(x, names)
        lab = check_label(label, "label", MAX_LABEL_LENGTH)
        task = self._task
        assert task is not None
        new_class = lab not in task.classes
        if task.n_samples >= MAX_TASK_SAMPLES:
            raise SizeLimitError(
                f"the task already holds {task.n_samples} samples, the most one task may hold "
                f"(MAX_TASK_SAMPLES; the exact learner's factor takes 4 bytes per n², "
                f"{4 * MAX_TASK_SAMPLES**2 / 1e9:.1f} GB at the limit); this sample was not "
                f"learned: save the model if you want to keep it, then start a new task "
                f"(reset_task) on the same priors")
        if new_class and task.n_classes >= MAX_CLASSES:
            raise SizeLimitError(f"the task already has {task.n_classes} classes (the limit)")
        pred = task.learn_one(z, lab, return_prediction=predict) or ""
        self._version += 1
        return AddSampleResult(pred, pred == lab, new_class, task.n_samples)

    def classify(self, x: ArrayLike, names: Sequence[str] | None = None) -> Classification:
        """Classify one descriptor with the task model (no state change).

        ``unknown`` is :func:`~transfer_learner.novelty.unknown_score` (the top class score)
        below ``config.unknown_threshold``: no taught class claims the descriptor.
        """
        z = self._task_vector(x, names)
        task = self._task
        assert task is not None
        if task.n_classes == 0:
            raise ClassCountError("the task has no classes yet; add a labelled sample first")
        scores = task.decision_function(z[None, :])[0]
        win = int(np.argmax(scores))
        confidence = float(1.0 / np.sum(np.exp(scores - scores[win])))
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
            unknown=bool(unknown_score(scores) < self.config.unknown_threshold),
            priors=priors,
            prior_weights=weights,
        )

    # -- persistence (the format is the store's) -----------------------------------------
    def save(self, directory: str | Path) -> Path:
        """Write the whole state to ``directory`` atomically; returns the manifest path."""
        return store.save_state(self.snapshot(), directory)

    def load(self, directory: str | Path) -> None:
        """Replace the learned state with a saved one; on any error nothing changes.

        The live :attr:`config` (limits, thresholds, defaults for new tasks) is kept;
        the saved task keeps the options it was created with. ``model_version`` is
        the saved one in a fresh learner, and never decreases otherwise.
        """
        self.adopt(store.load_state(directory))

    def snapshot(self) -> LearnerState:
        """The learned state as one record (the task learner shared, not copied)."""
        priors = None
        config = self.config
        if self._bank is not None:
            assert self._standardizer is not None
            assert self._prior_model is not None
            assert self._result is not None
            priors = Priors(self._standardizer, self._prior_model, self._result)
            # The metric the installed priors were trained with, which a load checks against
            # the standardiser (the live config's may differ after a load).
            metric: Metric = "standard" if self._standardizer.projection is None else "within_class"
            config = replace(config, metric=metric)
        return LearnerState(config, self._method, self._version, self._names, self._dim,
                            self._prior_X, tuple(self._prior_labels), priors, self._task)

    def adopt(self, state: LearnerState) -> None:
        """Take over a learned state (e.g. one :func:`~transfer_learner.store.load_state` read).

        The swap half of :meth:`load`: a caller can read and validate files without its
        lock and swap under it. The live config and the version rule of :meth:`load` apply.
        """
        version = (state.model_version if self._version == 0
                   else max(state.model_version, self._version + 1))
        self._method = state.method
        self._names = state.names
        self._dim = state.dim
        self._prior_X = state.prior_X
        self._prior_labels = list(state.prior_labels)
        p = state.priors
        self._standardizer = None if p is None else p.standardizer
        self._prior_model = None if p is None else p.model
        self._bank = None if p is None else PriorBank([p.model])
        self._result = None if p is None else p.result
        self._task = state.task
        self._version = version
