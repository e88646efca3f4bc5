"""ROS 2 node hosting the TransferLearner: services, topic-driven learning, diagnostics.

The node adds no learning logic of its own: it converts messages to arrays, calls the
library under one lock, and turns every LearnerError into ``success: false`` with the
library's message, so a bad request never changes the model or stops the node. With
``model_dir`` set, each acknowledged change is on disk (atomically) before the response.
No file is read or written under the learner lock: a change is serialised under it and
written after it is released (one writer at a time, never an older state over a newer
one); a load reads and validates outside it and only swaps under it. A ``model_dir``
that is not empty and not a readable store of this learner stops the start-up with the
reason (exit code 1), its files untouched. The actions (recognize_object, fit_priors) are
served by :mod:`transfer_learner.learner_actions` through the few methods below that it
calls (``recognition_refusal``, ``classify_values``, ``learn_values``, ``fit_priors``).
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rcl_interfaces.msg import SetParametersResult
from rclpy.callback_groups import (
    CallbackGroup,
    MutuallyExclusiveCallbackGroup,
    ReentrantCallbackGroup,
)
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from tactile_common.node import (
    declare_parameters,
    described,
    diagnostics,
    float_range,
    int_range,
    run_node,
)
from tactile_common.qos import EVENT_QOS
from texture_features.errors import TextureFeaturesError
from texture_features.table import DescriptorTable

from tactile_common import topics
from tactile_interfaces.msg import TextureDescriptor, TextureRecognition
from tactile_interfaces.srv import (
    AddSample,
    Classify,
    GetStatus,
    LoadModels,
    ResetTask,
    SaveModels,
    TrainPriors,
)
from transfer_learner.errors import LearnerError
from transfer_learner.lambda_search import compile_kernels
from transfer_learner.learner import LearnerConfig, PriorSearch, TransferLearner
from transfer_learner.learner_actions import ACTION_THREADS, LearnerActions, fill_training
from transfer_learner.lssvm import Progress
from transfer_learner.results import Classification
from transfer_learner.standardize import METRICS
from transfer_learner.state import PriorTrainingResult
from transfer_learner.store import ModelDir, Pending, load_state, open_store

TOPIC_LEARNING = ("auto", "priors", "task", "none")
Req = TypeVar("Req")
Resp = TypeVar("Resp")


class TransferLearnerNode(Node):
    """Serves /transfer_learner/* and learns from /texture_features/descriptors."""

    def __init__(self) -> None:
        super().__init__("transfer_learner")
        self._lock = threading.Lock()
        self._declare_parameters()
        self._model_dir = str(self.get_parameter("model_dir").value)
        config = LearnerConfig(
            method=str(self.get_parameter("method").value),  # type: ignore[arg-type]
            metric=str(self.get_parameter("feature_metric").value),  # type: ignore[arg-type]
            unknown_threshold=float(self.get_parameter("unknown_threshold").value),
            max_features=int(self.get_parameter("max_descriptor_dim").value),
        )
        self._learner = TransferLearner(config)
        compile_kernels()  # before any service exists: no request waits for the compiler
        self._models = ModelDir(self._model_dir)
        if self._model_dir:
            saved, removed = open_store(self._model_dir)
            if removed:
                self.get_logger().info(
                    f"removed {len(removed)} temp file(s) of interrupted saves from "
                    f"{self._model_dir}: {', '.join(removed)}")
            if saved is not None:
                self._learner.adopt(saved)
                self.get_logger().info(
                    f"resumed from {self._model_dir}: phase {self._learner.phase}, "
                    f"model version {self._learner.model_version}"
                )
        self._training = False
        self._status: dict[str, Any] = self._learner.status()
        self._requests: deque[float] = deque(maxlen=1000)
        self._last_error = ""
        self.add_on_set_parameters_callback(self._on_set_parameters)

        mutating = MutuallyExclusiveCallbackGroup()
        reading = ReentrantCallbackGroup()
        ns = "~/"
        # Every request but get_status goes through _guard (a refusal, never a crash).
        guarded: list[tuple[Any, str, Callable[[Any, Any], None], CallbackGroup]] = [
            (TrainPriors, "train_priors", self._train_priors, reading),
            (ResetTask, "reset_task", self._reset_task, mutating),
            (AddSample, "add_sample", self._add_sample, mutating),
            (Classify, "classify", self._classify, reading),
            (SaveModels, "save_models", self._save_models, mutating),
            (LoadModels, "load_models", self._load_models, mutating),
        ]
        for srv_type, name, handler, group in guarded:
            self.create_service(srv_type, ns + name, self._guard(handler, srv_type.Response),
                                callback_group=group)
        self.create_service(GetStatus, ns + "get_status", self._get_status, callback_group=reading)
        self._actions = LearnerActions(self, self)

        events = EVENT_QOS
        self._recognition_pub = self.create_publisher(
            TextureRecognition, ns + "recognition", events)
        self.create_subscription(
            TextureDescriptor, topics.DESCRIPTORS, self._on_descriptor, events,
            callback_group=mutating,
        )
        self._diag_pub = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, 10)
        period = float(self.get_parameter("diagnostics_period_s").value)
        self.create_timer(period, self._publish_diagnostics, callback_group=reading)
        self.get_logger().info(f"ready: phase {self._learner.phase}")

    # -- parameters ------------------------------------------------------------------
    def _declare_parameters(self) -> None:
        defaults = LearnerConfig()
        declare_parameters(self, [
            ("model_dir", "", described("Directory the learner state persists in; empty "
                                        "keeps it in memory only.")),
            ("method", "hybrid", described("Task learner of the next reset_task.",
                                           choices=("hybrid", "no_transfer"))),
            ("feature_metric", defaults.metric, described(
                "Metric the next train_priors learns from the labelled prior samples "
                "(docs/results.md).", choices=METRICS)),
            ("topic_learning", "auto", described(
                "What labelled descriptors on /texture_features/descriptors train: auto = "
                "prior samples until the priors are trained, then the current task.",
                read_only=False, choices=TOPIC_LEARNING)),
            ("unknown_threshold", defaults.unknown_threshold, described(
                "A top class score below this marks the texture unknown (no taught class "
                "claims it; transfer_learner.novelty, docs/results.md).")),
            ("max_descriptor_dim", 4096, int_range(1, 65536, "Largest descriptor accepted.")),
            ("diagnostics_period_s", 1.0, float_range(0.1, 60.0, "Period of /diagnostics.")),
        ])

    def _on_set_parameters(self, params: list[Parameter]) -> SetParametersResult:
        for p in params:
            if p.name == "topic_learning" and p.value not in TOPIC_LEARNING:
                return SetParametersResult(
                    successful=False,
                    reason=f"topic_learning must be one of {TOPIC_LEARNING}, got {p.value!r}")
        return SetParametersResult(successful=True)

    # -- request plumbing ------------------------------------------------------------
    def _guard(
        self, handler: Callable[[Req, Resp], None], response_cls: type[Resp]
    ) -> Callable[[Req, Resp], Resp]:
        """Run a handler; any LearnerError (or bug) becomes success=false, never a crash."""

        def _serve(request: Req, response: Resp) -> Resp:
            self._requests.append(time.monotonic())
            try:
                handler(request, response)
                response.success = True  # type: ignore[attr-defined]
            except LearnerError as exc:
                self._fail(response, str(exc))
            except (OSError, ValueError) as exc:
                self._fail(response, f"{type(exc).__name__}: {exc}")
            except Exception as exc:
                self.get_logger().error(f"internal error serving a request: {exc!r}")
                self._fail(response, f"internal error: {type(exc).__name__}: {exc}")
            return response

        return _serve

    def _fail(self, response: Any, message: str) -> None:
        response.success = False
        response.message = message
        self._last_error = message
        self.get_logger().warning(f"request refused: {message}")

    def _commit(self) -> Pending | None:
        """After a state change (lock held): refresh the status, serialise for model_dir."""
        self._status = self._learner.status()
        return self._models.commit(self._learner.snapshot())

    # -- services ----------------------------------------------------------------------
    def _train_priors(self, req: TrainPriors.Request, res: TrainPriors.Response) -> None:
        fill_training(res, *self.fit_priors(req))

    def fit_priors(
        self, req: Any, progress: Progress | None = None
    ) -> tuple[PriorTrainingResult, str]:
        """Train and install priors for a train_priors request or a fit_priors goal (the
        same fields); ``progress`` follows the grid search and may raise to cancel, which
        leaves the current priors untouched. Returns the result and its message."""
        with self._lock:
            if self._training:
                raise LearnerError("prior training is already in progress")
            self._training = True
        try:
            # One table in memory at a time. The file is read and the priors trained
            # outside the lock: classify and get_status stay responsive. load reads only
            # a bounded regular file, so a FIFO or a device cannot block this thread.
            search = PriorSearch(list(req.gammas), list(req.cs), req.selection)
            X = labels = names = None
            if req.descriptor_file:
                try:
                    table = DescriptorTable.load(req.descriptor_file)
                except TextureFeaturesError as exc:
                    raise LearnerError(f"descriptor_file: {exc}") from None
                X, labels, names = table.values, list(table.labels), list(table.names)
            prepared = self._learner.prepare_priors(X, labels, names=names, search=search,
                                                    progress=progress)
            with self._lock:
                result = self._learner.commit_priors(prepared)
                pending = self._commit()
        finally:
            self._training = False
        self._models.persist(pending)
        return result, (f"trained {len(result.priors)} priors on {result.n_samples} samples: "
                        f"gamma={result.gamma:.4g}, C={result.C:.4g}, {result.selection} "
                        f"accuracy {result.selection_accuracy:.3f}")

    # -- what the actions call ---------------------------------------------------------
    def recognition_refusal(self, label: str) -> str:
        """Why a recognize goal cannot run now ("" when it can)."""
        s = self._status
        if s["phase"] != "task":
            return (f"the learner is in phase {s['phase']}, not task: train the priors "
                    "(train_priors or fit_priors) and start a task (reset_task) first")
        if not s["classes"] and not label:
            return ("the task has no classes yet: learn some first (add_sample, or a "
                    "recognize_object goal with a label)")
        return ""

    def classify_values(self, values: Any, names: list[str]) -> Classification | None:
        """The learner's answer for one descriptor; None while the task has no class."""
        with self._lock:
            if not self._status["classes"]:
                return None
            return self._learner.classify(np.asarray(values), names)

    def learn_values(self, values: Any, names: list[str], label: str) -> None:
        """Learn one task sample as add_sample does (persisted before it returns)."""
        self._add_sample(AddSample.Request(values=list(values), names=names, label=label),
                         AddSample.Response())

    @property
    def unknown_threshold(self) -> float:
        return float(self.get_parameter("unknown_threshold").value)

    def _reset_task(self, req: ResetTask.Request, res: ResetTask.Response) -> None:
        with self._lock:
            self._learner.reset_task(req.method or None)
            pending = self._commit()
        self._models.persist(pending)
        res.message = f"new {self._learner.method} task on {len(self._status['priors'])} priors"

    def _add_sample(self, req: AddSample.Request, res: AddSample.Response) -> None:
        with self._lock:
            out = self._learner.add_sample(np.asarray(req.values), req.label, list(req.names))
            pending = self._commit()
        self._models.persist(pending)
        res.predicted_label = out.predicted_label
        res.was_correct = out.was_correct
        res.new_class = out.new_class
        res.n_samples = out.n_samples
        res.message = f"learned sample {out.n_samples} ({req.label})"

    def _classify(self, req: Classify.Request, res: Classify.Response) -> None:
        with self._lock:
            out = self._learner.classify(np.asarray(req.values), list(req.names))
        res.label = out.label
        res.classes = list(out.classes)
        res.scores = list(out.scores)
        res.confidence = out.confidence
        res.unknown = out.unknown
        res.priors = list(out.priors)
        res.prior_weights = list(out.prior_weights)
        res.message = "unknown texture" if out.unknown else f"recognised {out.label}"

    def _save_models(self, req: SaveModels.Request, res: SaveModels.Response) -> None:
        if not req.directory:
            raise LearnerError("directory is empty")
        with self._lock:
            snapshot = self._models.snapshot(self._learner.snapshot())
        path = self._models.save_copy(req.directory, snapshot)
        res.path = str(path)
        res.message = f"saved model version {snapshot[1].model_version} to {path}"

    def _load_models(self, req: LoadModels.Request, res: LoadModels.Response) -> None:
        if not req.directory:
            raise LearnerError("directory is empty")
        try:
            fresh = load_state(req.directory)  # read and validated without the lock
        except LearnerError as exc:
            raise LearnerError(
                f"cannot load {req.directory}: {exc}; the current model is unchanged") from None
        with self._lock:
            self._learner.adopt(fresh)
            pending = self._commit()
        self._models.persist(pending)
        res.message = f"loaded {req.directory}: phase {self._status['phase']}"

    def _get_status(self, _req: GetStatus.Request, res: GetStatus.Response) -> GetStatus.Response:
        s = self._status  # a snapshot replaced whole after each change: no lock needed
        res.success = True
        res.phase = s["phase"]
        res.method = s["method"]
        res.priors = list(s["priors"])
        res.classes = list(s["classes"])
        res.samples_per_class = [int(n) for n in s["samples_per_class"]]
        res.n_prior_samples = int(s["n_prior_samples"])
        res.descriptor_dim = int(s["descriptor_dim"])
        res.model_version = int(s["model_version"])
        res.training = self._training
        unsaved = self._models.unsaved
        res.message = f"phase {s['phase']}" + (f"; {unsaved}" if unsaved else "")
        return res

    # -- topics ------------------------------------------------------------------------
    def _on_descriptor(self, msg: TextureDescriptor) -> None:
        self._actions.descriptor(msg)  # a recognize goal may be waiting for this trial
        mode = str(self.get_parameter("topic_learning").value)
        values = np.asarray(msg.values)
        names = list(msg.names)
        try:
            pending = None
            with self._lock:
                phase = self._learner.phase
                if phase == "task" and self._status["classes"]:
                    self._publish_recognition(msg, values, names)
                if msg.label and mode in ("auto", "priors") and phase != "task":
                    self._learner.add_prior_samples(values[None, :], [msg.label], names)
                    pending = self._commit()
                elif msg.label and mode in ("auto", "task") and phase == "task":
                    self._learner.add_sample(values, msg.label, names, predict=False)
                    pending = self._commit()
            self._models.persist(pending)
        except LearnerError as exc:
            self._last_error = f"descriptor {msg.trial_id}: {exc}"
            self.get_logger().warning(f"descriptor {msg.trial_id} refused: {exc}")
        except Exception as exc:  # a bad message must not stop the node
            self._last_error = f"descriptor {msg.trial_id}: internal error {exc!r}"
            self.get_logger().error(self._last_error)

    def _publish_recognition(self, msg: TextureDescriptor, values: Any, names: list[str]) -> None:
        out = self._learner.classify(values, names)
        rec = TextureRecognition()
        rec.header = msg.header
        rec.trial_id = msg.trial_id
        rec.label = out.label
        rec.classes = list(out.classes)
        rec.scores = list(out.scores)
        rec.confidence = out.confidence
        rec.unknown = out.unknown
        rec.true_label = msg.label
        self._recognition_pub.publish(rec)

    def _publish_diagnostics(self) -> None:
        s = self._status
        now = time.monotonic()
        rate = sum(1 for t in self._requests if now - t <= 10.0) / 10.0
        level = (DiagnosticStatus.ERROR if self._models.unsaved else
                 DiagnosticStatus.WARN if self._last_error else DiagnosticStatus.OK)
        pairs = {
            "phase": s["phase"], "method": s["method"], "priors": len(s["priors"]),
            "classes": len(s["classes"]), "prior_samples": s["n_prior_samples"],
            "task_samples": s["n_task_samples"], "model_version": s["model_version"],
            "request_rate_hz": f"{rate:.2f}", "training": self._training,
            "last_error": self._last_error, "model_dir": self._model_dir or "(memory only)",
            "unsaved": self._models.unsaved,
        }
        message = self._models.unsaved or self._last_error or f"phase {s['phase']}"
        self._diag_pub.publish(diagnostics(self, level, message, pairs))


def main(args: list[str] | None = None) -> None:
    # A model_dir that cannot be loaded is refused at start-up rather than overwritten.
    run_node(TransferLearnerNode, "transfer_learner: cannot start: ", (LearnerError,),
             args=args,
             executor=lambda: MultiThreadedExecutor(num_threads=4 + ACTION_THREADS))
