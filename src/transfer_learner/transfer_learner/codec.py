"""The learner state as named arrays plus JSON metadata, and back (the store's content layer).

:func:`encode` turns a :class:`~transfer_learner.state.LearnerState` into the npz members
and metadata of docs/model-format.md; :func:`decode` rebuilds one, validating every piece
(shapes, finiteness, ranges, labels) and raising ModelFileError, never half-building. The
settings dataclasses travel through one generic helper pair, :func:`settings_to_dict` and
:func:`settings_from_dict`. Options this library no longer offers are accepted in a saved
file only with the value that is now fixed (anything else would not be the saved model).
"""

from __future__ import annotations

import dataclasses
import json
import typing
from collections.abc import Mapping
from dataclasses import replace
from typing import Any, TypeVar

import numpy as np
from numpy.typing import NDArray

from transfer_learner.errors import LabelError, LearnerError, ModelFileError
from transfer_learner.hybrid import HybridConfig, HybridLearner
from transfer_learner.kernels import Kernel
from transfer_learner.lambda_search import PATIENCE, STEP0, TOL
from transfer_learner.lssvm import LSSVMModel
from transfer_learner.multikt import MultiKTConfig
from transfer_learner.online_base import OnlineLearner
from transfer_learner.pa import PA_OPTIONS, KernelPA
from transfer_learner.priors import PriorBank
from transfer_learner.settings import METHODS, LearnerConfig
from transfer_learner.standardize import Standardizer
from transfer_learner.state import LearnerState, Priors, PriorTrainingResult, TaskLearner
from transfer_learner.validation import FloatArray, check_label, positive_float

T = TypeVar("T")
Arrays = dict[str, NDArray[Any]]
_IGNORED = object()
"""Marks a retired option whose saved value does not matter (the live config decides)."""
RETIRED: dict[type, dict[str, object]] = {
    # The façade's limits and grids are the live learner's: a loaded config is only checked.
    LearnerConfig: {name: _IGNORED for name in (
        "gammas", "cs", "n_folds", "seed", "pa", "confidence_temperature", "max_prior_samples",
        "max_task_samples", "max_classes", "max_grid", "max_label_length")},
    # The PA-step and refit-schedule options of format 2 (the LearnerConfig copy is only
    # checked; a format-2 hybrid task's own config is checked by _format2_task_config).
    HybridConfig: {name: _IGNORED for name in (
        "init_phi", "eta", "multiclass", "sigma_init", "sigma_scale", "init_in_margin",
        "refit_each_sample", "refit_max_samples", "refit_growth")},
    # A task's C is saved with the task; the λ search's constants are fixed now.
    MultiKTConfig: {"C": _IGNORED, "solver": "subgradient", "patience": PATIENCE, "tol": TOL,
                    "step0": STEP0, "min_relevance": None, "clip_prior_outputs": False},
}
"""Options a format-2 file may hold that the settings no longer have, with the only value
this library can honour."""
FORMAT_VERSION = 3
"""The layout :func:`encode` writes (the store's manifest carries the same number)."""


def settings_to_dict(obj: Any) -> dict[str, Any]:
    """A settings dataclass (nested ones included) as a JSON-friendly dict."""
    return dataclasses.asdict(obj)


def settings_from_dict(cls: type[T], raw: object) -> T:
    """Inverse of :func:`settings_to_dict`, field types from the class; ModelFileError if bad."""
    if not isinstance(raw, dict):
        raise ModelFileError(f"{cls.__name__} options are not a JSON object: {raw!r}")
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    retired = RETIRED.get(cls, {})
    kwargs: dict[str, Any] = {}
    for key, value in raw.items():
        if key in names:
            sub = hints[key]
            nested = isinstance(sub, type) and dataclasses.is_dataclass(sub)
            kwargs[key] = settings_from_dict(sub, value) if nested else value
        elif key in retired:
            fixed = retired[key]
            if fixed is not _IGNORED and value != fixed:
                raise ModelFileError(
                    f"the model was saved with {cls.__name__} option {key}={value!r}, which "
                    f"this library no longer offers (only {fixed!r})")
        else:
            raise ModelFileError(f"unknown {cls.__name__} option {key!r} in the model file")
    try:
        return cls(**kwargs)
    except (LearnerError, TypeError) as exc:
        raise ModelFileError(f"invalid {cls.__name__} options in the model file: {exc}") from None


def _json_settings(cls: type[T], text: str) -> T:
    try:
        raw = json.loads(text)
    except ValueError as exc:
        raise ModelFileError(f"{cls.__name__} options are not valid JSON: {exc}") from None
    return settings_from_dict(cls, raw)


def _dumps(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True)


# -- encoding ------------------------------------------------------------------------------
def encode(state: LearnerState) -> tuple[Arrays, dict[str, Any]]:
    """(arrays, metadata) of a state, the content of one npz (docs/model-format.md)."""
    arrays: Arrays = {
        "prior.X": state.prior_X.copy(),
        "prior.labels": np.asarray(state.prior_labels, dtype=np.str_).reshape(-1),
    }
    meta: dict[str, Any] = {
        "config": _dumps(settings_to_dict(state.config)),
        "method": state.method,
        "model_version": state.model_version,
        "names": list(state.names) if state.names is not None else None,
        "dim": state.dim,
        "has_priors": state.priors is not None,
        "task": None,
        "format_version": FORMAT_VERSION,
    }
    if state.priors is not None:
        std, m = state.priors.standardizer, state.priors.model
        arrays.update({
            "standardizer.mean": std.mean,
            "standardizer.scale": std.scale,
            **({} if std.projection is None else {"standardizer.projection": std.projection}),
            "priors.support": m.support,
            "priors.alpha": m.alpha,
            "priors.bias": m.bias,
            "priors.classes": np.asarray(m.classes, dtype=np.str_),
        })
        if m.loo_auc is not None and m.loo_auc_z is not None:
            arrays["priors.loo_auc"] = m.loo_auc
            arrays["priors.loo_auc_z"] = m.loo_auc_z
        meta["priors"] = {"kernel": m.kernel.kind, "gamma": m.kernel.gamma, "C": m.C,
                          "result": dataclasses.asdict(state.priors.result)}
    if state.task is not None:
        meta["task"] = "hybrid" if isinstance(state.task, HybridLearner) else "no_transfer"
        for k, v in task_arrays(state.task).items():
            arrays["task." + k] = v
    return arrays, meta


def task_arrays(task: TaskLearner) -> Arrays:
    """The ``task.*`` members of a task learner (without the prefix)."""
    if isinstance(task, HybridLearner):
        task.ensure_fit()  # a due refit runs first: the state is the model in use
    n, M = task._n, len(task._classes)
    out: Arrays = {
        "X": task._X[:n].copy(),
        "y": task._y[:n].copy(),
        "A": task._A[:n, :M].copy(),
        "classes": np.asarray(task._classes, dtype=np.str_).reshape(M),
        "kernel_kind": np.asarray(task.kernel.kind),
        "kernel_gamma": np.asarray(task.kernel.gamma),
    }
    if isinstance(task, KernelPA):
        out["config"] = np.asarray(_dumps(PA_OPTIONS))
        out["n_features"] = np.asarray(task.n_features)
        return out
    r = 1 + task._K + M
    out.update({
        "config": np.asarray(_dumps(settings_to_dict(task.config))),
        "C": np.asarray(task.C),
        "P": task._P[:n].copy(),
        "W": task._W[:n, :r].copy(),
        "Z": task._Z[:n, :r].copy(),
        "diag": task._diag[:n].copy(),
        "chol": task._chol[: n * (n + 1) // 2].copy(),
        "b": task._b[:M].copy(),
        "lam": task._lam[:M].copy(),
        "active": task._active.copy(),
        "refactors": np.asarray(task.refactors),
    })
    return out


# -- decoding ------------------------------------------------------------------------------
def decode(arrays: Mapping[str, NDArray[Any]], meta: Mapping[str, Any]) -> LearnerState:
    """Rebuild a state from :func:`encode` output, validating every piece."""
    try:
        return _decode(arrays, meta)
    except ModelFileError:
        raise
    except KeyError as exc:
        raise ModelFileError(f"model state lacks the member or field {exc}") from None
    except (ValueError, TypeError, IndexError, AttributeError) as exc:
        raise ModelFileError(
            f"model state is inconsistent: {type(exc).__name__}: {exc}") from None


def _finite(arr: NDArray[Any], name: str) -> FloatArray:
    out = np.asarray(arr, dtype=np.float64)
    if not np.all(np.isfinite(out)):
        raise ModelFileError(f"{name} contains non-finite values")
    return out


def _decode(arrays: Mapping[str, NDArray[Any]], meta: Mapping[str, Any]) -> LearnerState:
    version = meta.get("format_version", 2)
    if version not in (2, FORMAT_VERSION):
        raise ModelFileError(f"state metadata names an unknown layout {version!r}")
    raw_config = json.loads(meta["config"])
    if version == 2 and isinstance(raw_config, dict):
        # Format 2's task-learner options describe learners this library no longer has;
        # the saved LearnerConfig is only checked (the live one decides), so they are dropped.
        raw_config.pop("hybrid", None)
    config = settings_from_dict(LearnerConfig, raw_config)
    if meta["method"] not in METHODS:
        raise ModelFileError(f"unknown method {meta['method']!r}")
    dim = None if meta["dim"] is None else int(meta["dim"])
    prior_X = np.asarray(arrays["prior.X"], dtype=np.float64)
    labels = tuple(str(v) for v in arrays["prior.labels"])
    if prior_X.ndim != 2 or prior_X.shape[0] != len(labels):
        raise ModelFileError("prior samples and labels disagree in size")
    if labels and (dim is None or prior_X.shape[1] != dim):
        raise ModelFileError("prior samples have the wrong dimension")
    if not np.all(np.isfinite(prior_X)):
        raise ModelFileError("prior samples contain non-finite values")
    for lab in labels:
        check_label(lab)
    names = None
    if meta["names"] is not None:
        names = tuple(check_label(str(n), "descriptor name") for n in meta["names"])
        if dim is None or len(names) != dim:
            raise ModelFileError("descriptor names do not match the dimension")
    priors = _decode_priors(arrays, meta, config, dim) if meta["has_priors"] else None
    if priors is not None:
        dim = priors.model.n_features
    task: TaskLearner | None = None
    if meta["task"] is not None:
        if priors is None:
            raise ModelFileError("a task is stored without prior models")
        state = {k[5:]: v for k, v in arrays.items() if k.startswith("task.")}
        if meta["task"] == "hybrid" and version == 2:
            task = decode_format2_hybrid(state, PriorBank([priors.model]))
        elif meta["task"] == "hybrid":
            task = decode_hybrid(state, PriorBank([priors.model]))
        elif meta["task"] == "no_transfer":
            task = decode_pa(state)
        else:
            raise ModelFileError(f"unknown task kind {meta['task']!r}")
        if task.n_features != priors.model.n_features:
            raise ModelFileError("task and priors disagree on the dimension")
    return LearnerState(config, meta["method"], int(meta["model_version"]), names, dim,
                        prior_X, labels, priors, task)


def _decode_priors(arrays: Mapping[str, NDArray[Any]], meta: Mapping[str, Any],
                   config: LearnerConfig, dim: int | None) -> Priors:
    p = meta["priors"]
    kernel = Kernel(p["kernel"], float(p["gamma"]))
    classes = tuple(str(c) for c in arrays["priors.classes"])
    auc = arrays.get("priors.loo_auc")
    auc_z = arrays.get("priors.loo_auc_z")
    if (auc is None) != (auc_z is None):
        raise ModelFileError("priors.loo_auc and priors.loo_auc_z come together")
    model = LSSVMModel(
        kernel, float(p["C"]), _finite(arrays["priors.support"], "priors.support"),
        _finite(arrays["priors.alpha"], "priors.alpha"),
        _finite(arrays["priors.bias"], "priors.bias"), classes,
        None if auc is None else _finite(auc, "priors.loo_auc"),
        None if auc_z is None else _finite(auc_z, "priors.loo_auc_z"),
    )
    projection = arrays.get("standardizer.projection")
    if (config.metric == "standard") != (projection is None):
        raise ModelFileError(
            f"the model's metric {config.metric!r} disagrees with its standardiser "
            f"({'no' if projection is None else 'a'} projection stored)")
    std = Standardizer(arrays["standardizer.mean"], arrays["standardizer.scale"],
                       None if projection is None else
                       _finite(projection, "standardizer.projection"))
    if std.n_features != model.n_features or (dim is not None and dim != model.n_features):
        raise ModelFileError("standardizer and priors disagree on the dimension")
    r = dict(p["result"])
    r["priors"] = tuple(r["priors"])
    result = PriorTrainingResult(**r)
    if result.priors != classes:
        raise ModelFileError("prior names disagree with the prior models")
    return Priors(std, model, result)


def _kernel(state: Mapping[str, NDArray[Any]]) -> Kernel:
    try:
        return Kernel(str(state["kernel_kind"]), float(state["kernel_gamma"]))  # type: ignore[arg-type]
    except (ValueError, TypeError) as exc:
        raise ModelFileError(f"invalid kernel in model file: {exc}") from None


def _load_samples(task: OnlineLearner, state: Mapping[str, NDArray[Any]]) -> tuple[int, int]:
    """Install the validated sample store of a task; returns (samples, classes)."""
    X = np.asarray(state["X"], dtype=np.float64)
    y = np.asarray(state["y"], dtype=np.int64)
    A = np.asarray(state["A"], dtype=np.float64)
    classes = [str(c) for c in np.asarray(state["classes"]).ravel()]
    n, M = X.shape[0], len(classes)
    if X.ndim != 2 or X.shape[1] != task.n_features:
        raise ModelFileError(
            f"task samples have shape {X.shape}, expected (n, {task.n_features})")
    if y.shape != (n,) or A.shape != (n, M):
        raise ModelFileError(
            f"task arrays disagree in shape: {n} samples, {M} classes, labels {y.shape}, "
            f"coefficients {A.shape}")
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
    task._grow_rows(max(n, 1))
    task._grow_cols(max(M, 1))
    task._X[:n] = X
    # Same operation as in learn_one, so a reloaded learner is bit-identical.
    task._xsq[:n] = [float(row @ row) for row in X]
    task._y[:n] = y
    task._A[:n, :M] = A
    task._n = n
    task._classes = classes
    task._index = {c: i for i, c in enumerate(classes)}
    task._counts = [int(v) for v in np.bincount(y, minlength=M)] if M else []
    return n, M


def decode_pa(state: Mapping[str, NDArray[Any]]) -> KernelPA:
    """A no-transfer task from its :func:`task_arrays` (validated)."""
    options = json.loads(str(state["config"]))
    if options != PA_OPTIONS:
        raise ModelFileError(
            f"the no-transfer task was saved with options {options}, this library offers "
            f"only {PA_OPTIONS}")
    pa = KernelPA(_kernel(state), int(state["n_features"]))
    _load_samples(pa, state)
    return pa


def _array(state: Mapping[str, NDArray[Any]], key: str, shape: tuple[int, ...]) -> FloatArray:
    arr = np.asarray(state[key], dtype=np.float64)
    if arr.shape != shape:
        raise ModelFileError(f"task array {key} has shape {arr.shape}, expected {shape}")
    if not np.all(np.isfinite(arr)):
        raise ModelFileError(f"task array {key} contains non-finite values")
    return arr


def decode_hybrid(state: Mapping[str, NDArray[Any]], priors: PriorBank) -> HybridLearner:
    """A hybrid task from its :func:`task_arrays` and the priors it was trained with.

    The factor and the products are installed as saved (bit for bit), so the loaded learner
    answers and continues exactly as the saved one would have.
    """
    h = HybridLearner(priors, _json_settings(HybridConfig, str(state["config"])),
                      _kernel(state))
    n, M = _load_samples(h, state)
    h.C = positive_float(float(state["C"]), "C")
    K = priors.n_priors
    r = 1 + K + M
    active = np.asarray(state["active"], dtype=np.int64)
    k = active.shape[0]
    if active.ndim != 1 or (k and (active.min() < 0 or active.max() >= K)):
        raise ModelFileError("active prior indices out of range")
    if k and np.any(np.diff(active) <= 0):
        raise ModelFileError("active prior indices must be strictly increasing")
    chol = _array(state, "chol", (n * (n + 1) // 2,))
    pivots = chol[np.arange(n) * (np.arange(n) + 3) // 2] if n else chol[:0]
    if np.any(pivots <= 0.0):
        raise ModelFileError("task array chol is not a Cholesky factor (non-positive pivot)")
    h._P[:n] = _array(state, "P", (n, K))
    h._W[:n, :r] = _array(state, "W", (n, r))
    h._Z[:n, :r] = _array(state, "Z", (n, r))
    h._diag[:n] = _array(state, "diag", (n,))
    h._chol[: chol.shape[0]] = chol
    h._b[:M] = _array(state, "b", (M,))
    h._lam[:M] = _array(state, "lam", (M, K))
    h._set_active(active)
    h.refactors = int(state["refactors"])
    return h


FORMAT2_REFUSED = (
    "the task was saved (model format 2) by the paper's PA-step hybrid or with spaced-out "
    "refits, whose model this library can no longer reproduce; load refused, nothing "
    "changed: train the priors again (their samples are in prior.X) and start a new task")


def _format2_task_config(raw: object, n: int) -> HybridConfig:
    """The exact learner's config for a format-2 hybrid task saved in refit mode, or refused."""
    if not isinstance(raw, dict):
        raise ModelFileError(f"HybridConfig options are not a JSON object: {raw!r}")
    opts = dict(raw)
    cap = opts.get("refit_max_samples")
    refit = (opts.get("refit_each_sample") is True
             and opts.get("sigma_init", "ones") in ("ones", "zeros")
             and (cap is None or (isinstance(cap, int) and n <= cap))
             and isinstance(opts.get("multikt"), dict)
             and opts["multikt"].get("class_balance") is False)
    if not refit:
        raise ModelFileError(FORMAT2_REFUSED)
    return settings_from_dict(HybridConfig, opts)


def decode_format2_hybrid(state: Mapping[str, NDArray[Any]], priors: PriorBank) -> HybridLearner:
    """A format-2 hybrid task saved in refit mode, rebuilt by learning its samples in order.

    Its model was Multi-KT on all its samples plus a sigma-feature term the same for every
    class, which this learner no longer adds: labels, confidences and prior weights are the
    saved ones, each score differs by that common term. Anything else is refused.
    """
    X = _finite(state["X"], "task.X")
    y = np.asarray(state["y"], dtype=np.int64)
    classes = [str(c) for c in np.asarray(state["classes"]).ravel()]
    if X.ndim != 2 or y.shape != (X.shape[0],) or (y.size and (y.min() < 0
                                                                or y.max() >= len(classes))):
        raise ModelFileError("task samples, labels and classes disagree")
    config = _format2_task_config(json.loads(str(state["config"])), X.shape[0])
    h = HybridLearner(priors, replace(config, C=float(state["C"])), _kernel(state))
    if X.shape[1] != h.n_features:
        raise ModelFileError(f"task samples have {X.shape[1]} values, expected {h.n_features}")
    for row, c in zip(X, y, strict=True):
        h.learn_one(row, check_label(classes[int(c)]))
    if list(h.classes) != classes:
        raise ModelFileError("task classes are not in the order their samples opened them")
    return h


def round_trip(state: LearnerState) -> LearnerState:
    """Encode a state and decode it again in memory (metadata through JSON), as a save and
    a load would; raises ModelFileError where a load would refuse it."""
    arrays, meta = encode(state)
    return decode(arrays, json.loads(_dumps(meta)))
