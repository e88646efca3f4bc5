"""The paper's scenario end to end through the real graph, on the simulator.

Starts the simulator (faster than real time), the feature node, the learner and a bag
recorder as separate processes, then acts as the robot's application would, through the
graph's actions for long work: explores the prior objects (labelled, ``explore_object``) so
the learner collects prior samples, fits the priors (``fit_priors``, with grid feedback),
explores the new objects' training trials (``explore_object``), and for the hybrid and the
no-transfer learner streams the training descriptors one at a time through ``add_sample``.
The test trials are recognised with ``recognize_object`` (the learner has the hand explore
each new object and answers from the goal's own descriptors) once every new object has a
sample; those descriptors are classified again after each later step. Every call has a
timeout. Prints the accuracy table and where the bag, the models and the plot went.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
from biotac_driver_sim.objects import new_objects, prior_objects
from tactile_common.client import SyncClient
from tactile_common.sim_time import publishes_clock

from tactile_bringup.bringup import executable
from tactile_bringup.graph import domain_env, private_context
from tactile_bringup.supervisor import ProcessSpec, Supervisor
from tactile_common import topics

PRIOR_OBJECTS = prior_objects()
"""The paper's 10 prior spheres, as the shipped object library marks them."""
NEW_OBJECTS = new_objects()
"""The paper's 12 new objects."""
METHODS = ("hybrid", "no_transfer")


@dataclass
class DemoConfig:
    """Sizes of the demo run (the paper's protocol, reduced so it runs in minutes)."""

    prior_trials: int = 10
    """Explorations of each prior object (the priors' training set)."""
    new_train: int = 5
    """Training explorations of each new object: round t teaches every new object its t-th
    trial, in an order drawn from ``seed``, and the test trials are scored after it."""
    new_test: int = 5
    """Test explorations of each new object, recognised in one goal per object."""
    time_scale: float = 4.0
    """Simulated seconds per wall second; other than 1, the simulator publishes /clock and the
    bag recorder follows it, so the bag holds the simulated timeline."""
    rest_s: float = 0.5
    """Simulated seconds of rest between two trials."""
    sliding_duration_s: float = 3.0
    """Simulated seconds of one slide (shorter than the paper's)."""
    seed: int = 0
    """Seed of the simulator (its ``seed`` parameter) and of the order in which each round
    teaches the new objects."""
    out: Path = field(default_factory=lambda: Path("demo_output"))
    """Where the bag, the models and the plot go."""
    storage: str = "sqlite3"
    """The recorder's bag storage: "sqlite3" or "mcap"."""


def _log(text: str) -> None:
    print(f"[demo {time.strftime('%H:%M:%S')}] {text}", flush=True)


IDEMPOTENT = frozenset({"get_status", "classify"})
"""Calls the client may repeat after a lost reply: reads. A lost add_sample, reset_task or
save_models reply is an error, not a retry; an action goal is sent once (a lost acceptance
may still run it)."""
CALL_TIMEOUT_S = 30.0
"""How long one attempt waits for a reply, or a goal for its acceptance, before it counts
as lost."""


class GraphClient(SyncClient):
    """The application side: action and service clients and a descriptor subscription.

    Every call is bounded in time: a reply that never comes (the request or the reply lost
    on a starved machine) times out; idempotent calls are sent again, the others fail.
    """

    def __init__(self, context: Any = None, call_timeout_s: float = CALL_TIMEOUT_S) -> None:
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        from tactile_interfaces.action import ExploreObject, FitPriors, RecognizeObject
        from tactile_interfaces.msg import TextureDescriptor, TextureRecognition
        from tactile_interfaces.srv import (
            AddSample,
            Classify,
            GetStatus,
            ResetTask,
            SaveModels,
        )

        super().__init__("tactile_demo", context)
        self.call_timeout_s = call_timeout_s
        self.retries = 0
        events = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        self.descriptors: dict[int, Any] = {}
        self.recognitions: dict[int, Any] = {}
        self.node.create_subscription(
            TextureDescriptor, topics.DESCRIPTORS, self._on_descriptor, events)
        self.node.create_subscription(
            TextureRecognition, topics.RECOGNITION, self._on_recognition, events)
        lt = "/transfer_learner/"
        self.goal_types = {"explore_object": ExploreObject, "fit_priors": FitPriors,
                           "recognize_object": RecognizeObject}
        self.actions = {
            "explore_object": self.action_client(ExploreObject, "/biotac_sim/explore_object"),
            "fit_priors": self.action_client(FitPriors, lt + "fit_priors"),
            "recognize_object": self.action_client(RecognizeObject, lt + "recognize_object"),
        }
        self.clients = {
            "reset_task": self.client(ResetTask, lt + "reset_task"),
            "add_sample": self.client(AddSample, lt + "add_sample"),
            "classify": self.client(Classify, lt + "classify"),
            "save_models": self.client(SaveModels, lt + "save_models"),
            "get_status": self.client(GetStatus, lt + "get_status"),
        }

    def _on_descriptor(self, msg: Any) -> None:
        self.descriptors[int(msg.trial_id)] = msg

    def _on_recognition(self, msg: Any) -> None:
        self.recognitions[int(msg.trial_id)] = msg

    def wait_for_services(self, timeout_s: float = 60.0) -> None:
        deadline = time.monotonic() + timeout_s
        for name, client in self.clients.items():
            try:
                self.wait_for_service(client, max(0.0, deadline - time.monotonic()))
            except TimeoutError:
                raise RuntimeError(f"service {client.srv_name} ({name}) did not appear") from None
        for name, action in self.actions.items():
            try:
                self.wait_for_action_server(action, max(0.0, deadline - time.monotonic()))
            except TimeoutError:
                raise RuntimeError(f"action server {name} did not appear") from None
        # Explore only once every node listens: a trial event sent before is lost to it.
        for topic, count in ((topics.TACTILE, 2), (topics.TRIAL, 2),
                             (topics.DESCRIPTORS, 3)):
            try:
                self.spin_until(partial(self._subscribed, topic, count),
                                max(0.0, deadline - time.monotonic()), topic)
            except TimeoutError:
                raise RuntimeError(f"{topic} has fewer than {count} subscribers") from None

    def _subscribed(self, topic: str, count: int) -> bool:
        return self.node.count_subscribers(topic) >= count

    def call(self, name: str, timeout_s: float | None = None, attempts: int | None = None,
             **fields: Any) -> Any:
        """One service call; each attempt waits ``timeout_s`` (default call_timeout_s).

        Idempotent calls (IDEMPOTENT) get three attempts, the others one; then a
        RuntimeError names the service. A refusal (success false) raises at once.
        """
        client = self.clients[name]
        srv_type: Any = client.srv_type
        tries = attempts if attempts is not None else (3 if name in IDEMPOTENT else 1)
        timeout_s = self.call_timeout_s if timeout_s is None else timeout_s

        def lost(attempt: int) -> None:
            self.retries += 1
            _log(f"{client.srv_name}: no reply within {timeout_s:g} s; sending it again "
                 f"(attempt {attempt + 1} of {tries})")

        try:
            response, _ = self.call_service(client, srv_type.Request(**fields), timeout_s,
                                            tries, lost)
        except TimeoutError as exc:
            raise RuntimeError(str(exc)) from None
        if not response.success:
            raise RuntimeError(f"{client.srv_name} refused: {response.message}")
        return response

    def run_goal(self, name: str, result_timeout_s: float,
                 feedback: Callable[[Any], None] | None = None, **fields: Any) -> Any:
        """Send one goal of action ``name`` and wait for its result, each step bounded: the
        acceptance within call_timeout_s, the result within ``result_timeout_s`` (then the
        goal is cancelled). A rejected, aborted or cancelled goal raises RuntimeError with
        the server's reason."""
        from action_msgs.msg import GoalStatus

        action = self.actions[name]
        goal = self.goal_types[name].Goal(**fields)
        try:
            handle = self.send_goal(action, goal, self.call_timeout_s, feedback)
        except TimeoutError as exc:
            raise RuntimeError(f"{name}: {exc}") from None
        if not handle.accepted:
            raise RuntimeError(f"{name} rejected the goal (another one is running)")
        try:
            status, result = self.wait_result(handle, result_timeout_s)
        except TimeoutError:
            self.cancel_goal(handle, self.call_timeout_s)
            raise RuntimeError(f"{name}: no result within {result_timeout_s:g} s; the goal "
                               "was cancelled") from None
        if status != GoalStatus.STATUS_SUCCEEDED:
            raise RuntimeError(f"{name} failed: {result.message}")
        return result

    def warm_up(self, obj: str, trial_s: float) -> None:
        """Explore one unlabelled trial until its descriptor arrives: the graph has then
        matched end to end (a trial event published before that would be lost)."""
        for _ in range(5):
            trial = self.run_goal("explore_object", 30.0 + 3 * trial_s, object_name=obj,
                                  n_trials=1, publish_label=False).trial_ids[0]
            try:
                self.spin_until(partial(self.descriptors.__contains__, trial), 15.0 + trial_s,
                                "warm-up")
            except TimeoutError:
                continue
            return
        raise RuntimeError("no descriptor arrived for five warm-up trials")

    def explore(self, obj: str, n: int, label: bool, trial_s: float) -> list[int]:
        """explore_object for ``n`` trials, then their descriptors from the topic."""
        result = self.run_goal("explore_object", 60.0 + 3 * n * trial_s, object_name=obj,
                               n_trials=n, publish_label=label)
        ids = list(result.trial_ids)
        self.spin_until(lambda: all(i in self.descriptors for i in ids), 30.0,
                        f"{n} descriptors of {obj}")
        return ids

    def recognize(self, obj: str, n: int, trial_s: float) -> tuple[Any, list[Any]]:
        """recognize_object for ``n`` trials of the object in the hand: (result, feedback)."""
        feedback: list[Any] = []
        result = self.run_goal("recognize_object", 60.0 + 3 * n * trial_s, feedback.append,
                               object_name=obj, n_trials=n)
        self.spin_until(lambda: all(i in self.descriptors for i in result.trial_ids), 30.0,
                        f"the descriptors of {obj}'s test trials")
        return result, feedback


def graph_specs(config: DemoConfig, bag: Path, env: dict[str, str]) -> list[ProcessSpec]:
    """The demo's processes. Only the bag recorder follows /clock (tactile_common.sim_time's
    rule), so the bag holds the simulated timeline; the feature node windows trials by
    header stamps and the learner reads no clock, so use_sim_time would only cost them the
    /clock traffic."""
    return [
        ProcessSpec("biotac_sim_node", (
            executable("biotac_driver_sim", "biotac_sim_node"), "--ros-args",
            "-p", f"time_scale:={config.time_scale}", "-p", f"seed:={config.seed}",
            "-p", f"sliding_duration_s:={config.sliding_duration_s}",
            "-p", f"rest_s:={config.rest_s}"), env),
        ProcessSpec("texture_features_node", (
            executable("texture_features", "texture_features_node"),), env),
        ProcessSpec("transfer_learner_node", (
            executable("transfer_learner", "transfer_learner_node"),), env),
        ProcessSpec("bag_recorder", (
            executable("tactile_bags", "bag_recorder"), "--ros-args",
            "-p", f"use_sim_time:={str(publishes_clock(config.time_scale)).lower()}",
            "-p", f"path:={bag}",
            "-p", f"storage:={config.storage}"), env),
    ]


def run(config: DemoConfig) -> dict[str, Any]:
    out = config.out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    stamp = time.strftime("%Y%m%d-%H%M%S")
    bag = out / f"demo-{stamp}.bag"
    models = out / "models"
    domain = int(os.environ.get("ROS_DOMAIN_ID", str(40 + os.getpid() % 50)))
    env = domain_env(domain, out / "ros_log")
    os.environ["ROS_LOG_DIR"] = env["ROS_LOG_DIR"]  # the demo's own rclpy logs beside the nodes'
    specs = graph_specs(config, bag, env)
    trial_s = (config.sliding_duration_s + config.rest_s + 0.6) / config.time_scale
    rng = np.random.default_rng(config.seed)
    with Supervisor(specs, grace_s=10.0) as graph, private_context(domain) as context:
        _log(f"graph started: {graph.pids()} (domain {domain})")
        client = GraphClient(context)
        try:
            client.wait_for_services()
            client.warm_up(PRIOR_OBJECTS[0], trial_s)
            _log("services up; exploring the 10 prior objects (labelled)")
            for obj in PRIOR_OBJECTS:
                client.explore(obj, config.prior_trials, True, trial_s)
                _log(f"  explored {obj}: {config.prior_trials} trials")
            client.spin_until(
                lambda: client.call("get_status").n_prior_samples
                >= len(PRIOR_OBJECTS) * config.prior_trials, 30.0, "prior samples")
            grid: list[Any] = []
            res = client.run_goal("fit_priors", 600.0, grid.append)
            _log(f"fit_priors: {res.message}"
                 + (f" ({grid[-1].candidates_total} grid candidates)" if grid else ""))
            client.call("reset_task", method="hybrid")
            _log("exploring the 12 new objects (unlabelled: the application holds the labels)")
            train: dict[str, list[int]] = {}
            for obj in NEW_OBJECTS:
                train[obj] = client.explore(obj, config.new_train, False, trial_s)
                _log(f"  explored {obj}: {config.new_train} training trials")
            test: dict[str, list[int]] = {}
            table = _learn_and_evaluate(client, train, test, config, rng, trial_s)
            client.call("save_models", directory=str(models))
            _log(f"models saved to {models}")
            n_rec = sum(1 for i in client.recognitions if any(i in v for v in test.values()))
            if client.retries:
                _log(f"{client.retries} call(s) sent again after a lost reply")
        finally:
            client.close()
    plot = out / "demo_accuracy.png"
    _plot(table, plot)
    result = {"table": table, "bag": str(bag), "models": str(models), "plot": str(plot),
              "recognitions_on_topic": n_rec}
    (out / "demo_result.json").write_text(json.dumps(result, indent=2))
    _print_table(table)
    print(f"bag:    {bag}\nmodels: {models}\nplot:   {plot}")
    return result


def _recognize_tests(client: GraphClient, test: dict[str, list[int]], config: DemoConfig,
                     trial_s: float) -> float:
    """The test trials: one recognize_object goal per new object (the hand explores it, the
    learner answers). Fills ``test`` with their trial ids; returns the trial accuracy."""
    correct = objects = 0
    for obj in NEW_OBJECTS:
        result, feedback = client.recognize(obj, config.new_test, trial_s)
        test[obj] = list(result.trial_ids)
        correct += sum(f.trial_label == obj for f in feedback)
        objects += result.label == obj
    _log(f"  recognize_object: {objects} of {len(NEW_OBJECTS)} objects right from the scores "
         f"combined over their {config.new_test} test trials")
    return correct / (len(NEW_OBJECTS) * config.new_test)


def _learn_and_evaluate(
    client: GraphClient, train: dict[str, list[int]], test: dict[str, list[int]],
    config: DemoConfig, rng: np.random.Generator, trial_s: float,
) -> dict[str, list[float]]:
    table: dict[str, list[float]] = {"t": [], **{m: [] for m in METHODS}}
    orders = [rng.permutation(len(NEW_OBJECTS)) for _ in range(config.new_train)]
    for method in METHODS:
        client.call("reset_task", method=method)
        _log(f"{method}: learning the new objects one sample at a time")
        for t in range(config.new_train):
            for k in orders[t]:
                obj = NEW_OBJECTS[int(k)]
                d = client.descriptors[train[obj][t]]
                client.call("add_sample", values=list(d.values), names=list(d.names), label=obj)
            if not test:  # every new object has a sample now: recognise the test trials
                acc = _recognize_tests(client, test, config, trial_s)
            else:
                tests = [(obj, client.descriptors[i]) for obj, ids in test.items() for i in ids]
                acc = sum(client.call("classify", values=list(d.values),
                                      names=list(d.names)).label == obj
                          for obj, d in tests) / len(tests)
            table[method].append(acc)
            if method == METHODS[0]:
                table["t"].append(float(t + 1))
            _log(f"  {method} t={t + 1}: accuracy {acc:.3f} on "
                 f"{len(NEW_OBJECTS) * config.new_test} test trials")
    return table


def _print_table(table: dict[str, list[float]]) -> None:
    print("\n   t   hybrid  no_transfer")
    for i, t in enumerate(table["t"]):
        print(f"{int(t):4d}   {table['hybrid'][i]:.3f}   {table['no_transfer'][i]:.3f}")


def _plot(table: dict[str, list[float]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3.5))
    for method, style in zip(METHODS, ("o-", "s--"), strict=True):
        ax.plot(table["t"], table[method], style, label=method.replace("_", "-"))
    ax.set_xlabel("training samples per new object (t)")
    ax.set_ylabel("recognition accuracy")
    ax.set_ylim(0, 1.02)
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title("Simulated demo: 12 new objects, 10 priors")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="demo", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    d = DemoConfig()
    parser.add_argument("--out", type=Path, default=d.out, help="output directory")
    parser.add_argument("--prior-trials", type=int, default=d.prior_trials)
    parser.add_argument("--new-train", type=int, default=d.new_train)
    parser.add_argument("--new-test", type=int, default=d.new_test)
    parser.add_argument("--time-scale", type=float, default=d.time_scale)
    parser.add_argument("--seed", type=int, default=d.seed)
    parser.add_argument("--storage", choices=("sqlite3", "mcap"), default=d.storage)
    args = parser.parse_args(argv)
    if min(args.prior_trials, args.new_train, args.new_test) < 1 or args.time_scale <= 0:
        parser.error("trial counts must be ≥ 1 and --time-scale positive")
    config = DemoConfig(prior_trials=args.prior_trials, new_train=args.new_train,
                        new_test=args.new_test, time_scale=args.time_scale, seed=args.seed,
                        out=args.out, storage=args.storage)
    try:
        run(config)
    except (RuntimeError, TimeoutError) as exc:
        print(f"demo failed: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

