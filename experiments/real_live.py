"""real-live: the real BioTac recordings through the live feature and learner nodes.

Every other real-data run computes its descriptors offline, from the npz. This one plays
the recordings as a robot would deliver them and checks that the live graph computes and
learns exactly what the library does:

1. ``tactile_bags.recording_to_bag`` writes the chosen trials (default all 1000) as a bag
   (finger slot ``ff``, trial events labelled, no /clock) in a temporary directory under
   ``--out``, deleted at the end (it is ours; the dataset is only read).
2. Fresh ``texture_features_node`` and ``transfer_learner_node`` processes
   (``topic_learning:=none``: the learner learns only what the services give it) run on a
   private ROS domain; the installed ``bag_replay`` plays the bag at ``--rate``; the
   descriptors the feature node publishes are collected by trial id.
3. Live against offline: per trial the largest absolute difference between the live
   descriptor and the library's descriptor of the same npz trial; a trial is complete when
   its live descriptor came with its label and differs by at most ``EQUAL_TOL`` (a frame
   lost on the way changes the descriptor far more). The node's ``missing_fraction`` is
   reported, not tested: it also counts the gaps in the recording's own timestamps.
4. Repetition 0 of the real-data protocol through the learner node's services:
   ``train_priors`` from the live descriptors of the prior materials (written as a
   descriptor table), then per method ``reset_task``, ``add_sample`` in the protocol's
   order and ``classify`` of every new test trial after each round. It matches the library
   when the accuracy after every round equals the protocol's on the same split and every
   classify score equals the in-process façade's (``TransferLearner``) within ``SCORE_TOL``.
5. The protocol (``experiments.suite.run_curves``, the ``real`` run's draws) in the library
   on the live descriptors and on the offline ones, all repetitions.

Writes ``<out>/real-live.json`` and ``<out>/real-live.png`` (per-trial live-vs-offline
difference; live and offline curves).
"""

from __future__ import annotations

import argparse
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from types import FrameType
from typing import Any

import numpy as np
from numpy.typing import NDArray
from tactile_bags.bags import BagError
from tactile_bags.recording_to_bag import (
    BagOptions,
    RecordedTrial,
    npz_trials,
    parse_numbers,
    write_recording_bag,
)
from tactile_common.recordings import RecordingError
from texture_features.dataset import RealDataset
from texture_features.descriptors import DEFAULT_CONFIG, DescriptorExtractor
from texture_features.table import DescriptorTable
from threadpoolctl import threadpool_limits
from transfer_learner.learner import TransferLearner

from experiments.datasets import DescriptorSet, real_dataset_path
from experiments.errors import ExperimentError, ProtocolError
from experiments.protocol import Protocol, Split, draw_split
from experiments.results_io import write_json
from experiments.suite import CurveSpec, RunContext, real_choose, rep_streams, run_curves
from tactile_common import topics

NAME = "real-live"
FINGER = "ff"
DEFAULT_RATE = 4.0
"""Replay speed factor: 400 frames/s into the feature node, which the 2-core machine held
without losing a frame at load average 1-3 (docs/results.md gives the measured run; under
heavier load the replay passes take up the trials that lost frames)."""
GAP_S = 0.2
"""Time without frames between two converted trials (the feature node needs none)."""
EQUAL_TOL = 1e-9
SCORE_TOL = 1e-9
METHODS = ("hybrid", "no_transfer")
STARTUP_S = 60.0
CALL_S = 60.0
TRAIN_S = 600.0
RETRIES = 2
"""Passes after the first that replay the trials a loaded machine lost frames of."""
SETTLE_S = 10.0
"""After the player has exited, how long the collector still waits for descriptors."""
PLAY_MARGIN_S = 120.0
"""What the player may take beyond the bag's duration at the rate before it is stopped."""
FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class LiveOptions:
    """What to convert and how fast to play it."""

    rate: float = DEFAULT_RATE
    storage: str = "sqlite3"
    materials: tuple[int, ...] | None = None
    """1-based material indices (None: all)."""
    trials: tuple[int, ...] | None = None
    """Trial numbers within each material (None: all)."""

    def __post_init__(self) -> None:
        if not 0 < self.rate <= 100:
            raise ProtocolError(f"rate must be in (0, 100], got {self.rate:g}")


@dataclass(frozen=True)
class LiveTrial:
    """One descriptor as the feature node published it."""

    values: FloatArray
    label: str
    missing_fraction: float


DOMAIN_ID = 101
"""The run's own ROS_DOMAIN_ID: the highest of the ids ROS 2 calls safe on Linux (0-101; the
DDS ports of higher ones fall in the ephemeral range), apart from the tests' 1-100."""


@dataclass(frozen=True)
class LiveGraph:
    """The node processes, the client node and what it has collected."""

    client: Any
    collected: dict[int, LiveTrial]
    nodes: Any
    """The tactile_bringup.graph NodeGraph of the feature and learner nodes."""

    def check_alive(self) -> None:
        """ExperimentError naming a node process that has exited."""
        dead = {k: v for k, v in self.nodes.poll().items() if v is not None}
        if dead:
            raise ExperimentError(f"node process(es) exited: {dead}; their logs end: " + "; ".join(
                f"{k}: {self.nodes.tail(k)}" for k in dead))


@contextmanager
def live_graph(workdir: Path) -> Iterator[LiveGraph]:
    """Start the feature and learner node processes and a client collecting their
    descriptors by trial id; stop them all on leaving."""
    from tactile_bringup.graph import NodeGraph, private_client
    from tactile_common.qos import EVENT_QOS

    from tactile_interfaces.msg import TextureDescriptor

    collected: dict[int, LiveTrial] = {}

    def on_descriptor(msg: Any) -> None:
        collected[int(msg.trial_id)] = LiveTrial(
            np.asarray(msg.values, dtype=np.float64), str(msg.label),
            float(msg.missing_fraction))

    # rclpy's own SIGINT handler would only shut the context down and leave this run
    # spinning; without it Ctrl-C raises here and every context manager cleans up.
    with NodeGraph(DOMAIN_ID, workdir, grace_s=5.0) as nodes, private_client(
            "real_live_client", DOMAIN_ID, signal_handlers=False) as client:
        nodes.node("texture_features", "texture_features_node")
        nodes.node("transfer_learner", "transfer_learner_node",
                   params={"topic_learning": "none"})
        client.node.create_subscription(TextureDescriptor, topics.DESCRIPTORS,
                                        on_descriptor, EVENT_QOS)
        client.wait_for_peers({topics.DESCRIPTORS: 1},
                              "the feature node's descriptor topic", True, STARTUP_S)
        yield LiveGraph(client, collected, nodes)


def play(bag: Path, bag_s: float, rate: float, graph: LiveGraph, expected: set[int],
         workdir: Path) -> float:
    """Play the bag with the installed bag_replay while collecting; returns the seconds.

    The player gets the bag's duration at ``rate`` plus ``PLAY_MARGIN_S``; a node that
    exits or a player that fails or overruns ends the run with its log's last lines."""
    from tactile_bringup.bringup import executable

    log = workdir / "bag_replay.log"
    t0 = time.monotonic()
    deadline = t0 + bag_s / rate + PLAY_MARGIN_S
    with open(log, "wb") as out:
        proc = subprocess.Popen(
            [executable("tactile_bags", "bag_replay"), str(bag), "--rate", f"{rate:g}",
             "--no-clock", "--start-delay", "3"], env=graph.nodes.env, stdout=out,
            stderr=subprocess.STDOUT)
        try:
            while proc.poll() is None and time.monotonic() < deadline:
                graph.client.spin_for(0.5)
                graph.check_alive()
            settle = time.monotonic() + SETTLE_S
            while not expected <= graph.collected.keys() and time.monotonic() < settle:
                graph.client.spin_for(0.2)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    if proc.returncode != 0:
        tail = " | ".join(log.read_text(errors="replace").strip().splitlines()[-5:])
        raise ExperimentError(
            f"bag_replay {'overran its deadline' if proc.returncode < 0 else 'failed'} "
            f"(exit {proc.returncode}): {tail or 'no output'}")
    return time.monotonic() - t0


def _call(client: Any, srv: Any, name: str, timeout_s: float, attempts: int,
          **fields: Any) -> Any:
    """The client's NodeClient.call; a refused request is an ExperimentError naming the
    service (a reason to stop the run, not a crash)."""
    from tactile_bringup.graph import RefusedError

    try:
        return client.call(srv, name, timeout_s, attempts, **fields)
    except RefusedError as exc:
        raise ExperimentError(str(exc)) from None


def service_repetition(client: Any, data: DescriptorSet, trial_ids: Sequence[int],
                       split: Split, workdir: Path,
                       library: dict[str, FloatArray]) -> dict[str, Any]:
    """Repetition 0 through the learner node's services, against the library
    (``trial_ids``: the npz index of each row of ``data``)."""
    from tactile_interfaces.srv import AddSample, Classify, ResetTask, TrainPriors

    extractor = DescriptorExtractor(DEFAULT_CONFIG)
    table = DescriptorTable.from_rows(
        data.X[split.prior_train], extractor.names, split.prior_train_labels, "live",
        fingers=FINGER, blocks=extractor.blocks,
        trial_ids=np.asarray(trial_ids, dtype=np.int64)[split.prior_train])
    path = table.save(workdir / "live_prior_descriptors.npz")
    names = list(data.names)
    trained = _call(client, TrainPriors, "/transfer_learner/train_priors", TRAIN_S, 1,
                    descriptor_file=str(path))
    facade = TransferLearner()
    facade.train_priors(data.X[split.prior_train], list(split.prior_train_labels), names=names)
    out: dict[str, Any] = {"priors": list(trained.priors), "gamma": trained.gamma,
                           "C": trained.c}
    worst = 0.0
    truth = np.asarray(split.new_test_labels)
    for method in METHODS:
        _call(client, ResetTask, "/transfer_learner/reset_task", CALL_S, 1, method=method)
        facade.reset_task(method)
        acc = np.zeros(len(split.rounds))
        for t, rnd in enumerate(split.rounds):
            for row, label in rnd:
                values = data.X[row].tolist()
                _call(client, AddSample, "/transfer_learner/add_sample", CALL_S, 1,
                      values=values, names=names, label=label)
                facade.add_sample(data.X[row], label, names, predict=False)
            predicted = []
            for row in split.new_test:
                got = _call(client, Classify, "/transfer_learner/classify", CALL_S, 3,
                            values=data.X[row].tolist(), names=names)
                mine = facade.classify(data.X[row], names)
                order = [list(mine.classes).index(c) for c in got.classes]
                worst = max(worst, float(np.abs(np.asarray(got.scores)
                                                - np.asarray(mine.scores)[order]).max()))
                predicted.append(got.label)
            acc[t] = float(np.mean(np.asarray(predicted) == truth))
        out[method] = [float(v) for v in acc]
        out[f"{method}_equals_library"] = bool(np.array_equal(acc, library[method]))
    out["max_score_diff_vs_facade"] = worst
    out["matches"] = bool(worst <= SCORE_TOL
                          and all(out[f"{m}_equals_library"] for m in METHODS))
    return out


def _live_set(offline: DescriptorSet, ids: Sequence[int], live: dict[int, LiveTrial],
              complete: Sequence[int]) -> tuple[DescriptorSet, DescriptorSet]:
    """The live and offline descriptor sets over the complete trials, rows in trial order."""
    row_of = {i: k for k, i in enumerate(ids)}
    rows = [row_of[i] for i in complete]
    X = np.vstack([live[i].values for i in complete]) if complete else offline.X[:0]
    labels = tuple(offline.labels[r] for r in rows)
    return (DescriptorSet(X, labels, offline.names, "live"),
            DescriptorSet(offline.X[rows], labels, offline.names, offline.source))


def replay_all(trials: Sequence[RecordedTrial], offline: DescriptorSet, opts: LiveOptions,
               workdir: Path, graph: LiveGraph,
               progress: bool) -> tuple[list[dict[str, Any]], FloatArray, list[int]]:
    """Convert and play the trials, then again (up to ``RETRIES`` times) those that came
    incomplete, each pass in a bag of its own stamped after the previous one; returns the
    passes, the per-trial difference and the ids of the complete trials."""
    live = graph.collected
    ids = [t.trial_id for t in trials]
    row = {i: k for k, i in enumerate(ids)}
    diffs = np.full(len(ids), np.inf)
    passes: list[dict[str, Any]] = []
    pending, start_ns = list(trials), None
    for attempt in range(1 + RETRIES):
        bag = workdir / f"pass{attempt}.bag"
        t0 = time.perf_counter()
        summary = write_recording_bag(bag, pending, BagOptions(
            FINGER, opts.storage, gap_s=GAP_S, start_ns=start_ns))
        convert_s = time.perf_counter() - t0
        bag_s = (summary.last_ns - summary.first_ns) / 1e9
        if progress:
            print(f"{NAME}: pass {attempt}: {len(pending)} trials, {bag_s:.0f} s of bag time "
                  f"at rate {opts.rate:g} (about {bag_s / opts.rate / 60:.1f} min)",
                  file=sys.stderr)
        wanted = {t.trial_id for t in pending}
        for i in wanted:
            live.pop(i, None)
        play_s = play(bag, bag_s, opts.rate, graph, wanted, workdir)
        shutil.rmtree(bag)
        for i in wanted:
            got, k = live.get(i), row[i]
            if (got is not None and got.values.shape == offline.X[k].shape
                    and got.label == offline.labels[k]):
                diffs[k] = float(np.abs(got.values - offline.X[k]).max())
        pending = [t for t in pending if not diffs[row[t.trial_id]] <= EQUAL_TOL]
        passes.append({"trials": len(wanted), "incomplete_after": len(pending),
                       "bag_seconds": bag_s, "convert_seconds": convert_s,
                       "play_seconds": play_s})
        if not pending:
            break
        start_ns = summary.last_ns + 1_000_000_000
    complete = [i for k, i in enumerate(ids) if diffs[k] <= EQUAL_TOL]
    return passes, diffs, complete


def check_enough(labels: Sequence[str], protocol: Protocol, lost: Sequence[int] = ()) -> None:
    """ProtocolError unless the trials give at least 4 materials (2 prior, 2 new) and every
    material the protocol's trials; ``lost``, the trials that never came complete, is named."""
    counts: dict[str, int] = {}
    for label in labels:
        counts[label] = counts.get(label, 0) + 1
    short = {k: v for k, v in counts.items() if v < protocol.pool_size}
    why = (f"; trials never complete: {list(lost)[:20]}{' ...' if len(lost) > 20 else ''}"
           if lost else "")
    if len(counts) < 4:
        raise ProtocolError(f"the protocol needs at least 4 materials, got {len(counts)}{why}")
    if short:
        raise ProtocolError(f"the protocol needs {protocol.pool_size} trials per material; "
                            f"{short} have fewer (choose --trials or --protocol){why}")


def run(out: Path, seed: int = 0, reps: int | None = None, protocol: Protocol | None = None,
        options: LiveOptions | None = None, progress: bool = True) -> dict[str, Any]:
    """The whole run (see the module docstring); returns the result written to JSON."""
    opts = options or LiveOptions()
    protocol = protocol or Protocol()
    spec = CurveSpec(NAME, "real", 10, 50, (),
                     description="real BioTac data replayed through the live feature and "
                                 "learner nodes; the real run's draws")
    reps = spec.default_reps if reps is None else reps
    if reps < 1:
        raise ProtocolError(f"reps must be >= 1, got {reps}")
    t_start = time.perf_counter()
    dataset_path = real_dataset_path()
    trials = npz_trials(dataset_path, opts.materials, opts.trials)
    ids = [t.trial_id for t in trials]
    check_enough([t.label for t in trials], protocol)
    dataset = RealDataset.load(dataset_path)
    offline = DescriptorSet(np.vstack([dataset.window(i).descriptor(DEFAULT_CONFIG)
                                       for i in ids]),
                            tuple(t.label for t in trials),
                            DescriptorExtractor(DEFAULT_CONFIG).names, str(dataset_path))
    ctx = RunContext(out=out, seed=seed, protocol=protocol, cache_dir=None, progress=progress)
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=".real-live.", dir=out) as tmp:
        workdir = Path(tmp)
        with live_graph(workdir) as graph, threadpool_limits(limits=1):
            passes, diffs, complete = replay_all(trials, offline, opts, workdir, graph,
                                                 progress)
            live = graph.collected
            live_set, offline_set = _live_set(offline, ids, live, complete)
            check_enough(live_set.labels, protocol, [i for i in ids if i not in complete])
            choose = real_choose(live_set, spec.n_priors)
            streams = rep_streams(seed, spec.dataset, 0)
            priors, new = choose(streams)
            split = draw_split(live_set, priors, new, protocol, streams[1])
            first = run_curves(spec, replace(ctx, progress=False), 1, live_set, choose, {})
            services = service_repetition(graph.client, live_set, complete, split, workdir,
                                          {m: np.asarray(first[m]["mean"]) for m in METHODS})
    with threadpool_limits(limits=1):
        live_result = run_curves(spec, ctx, reps, live_set, choose, {})
        offline_result = run_curves(spec, ctx, reps, offline_set,
                                    real_choose(offline_set, spec.n_priors), {})
    curves_diff = max(float(np.abs(np.asarray(live_result[m]["mean"])
                                   - np.asarray(offline_result[m]["mean"])).max())
                      for m in METHODS)
    finite = diffs[np.isfinite(diffs)]
    result: dict[str, Any] = {
        "name": NAME,
        "protocol": {**live_result["protocol"], "replay": {
            **asdict(opts), "finger": FINGER, "gap_s": GAP_S, "retries": RETRIES}},
        "passes": passes,
        "t": live_result["t"],
        "hybrid": live_result["hybrid"],
        "no_transfer": live_result["no_transfer"],
        "offline_hybrid": offline_result["hybrid"],
        "offline_no_transfer": offline_result["no_transfer"],
        "live_curves_equal_offline": curves_diff == 0.0,
        "curves_max_abs_diff": curves_diff,
        "descriptor_max_abs_diff": float(finite.max()) if finite.size else None,
        "descriptor_diff_per_trial": {str(i): (float(d) if np.isfinite(d) else None)
                                      for i, d in zip(ids, diffs, strict=True)},
        "trials_complete": len(complete),
        "trials_complete_first_pass": len(ids) - passes[0]["incomplete_after"],
        "trials_total": len(ids),
        "trials_missing": [i for i in ids if i not in live],
        "live_missing_fraction_max": max((t.missing_fraction for t in live.values()),
                                         default=None),
        "service_repetition": services,
        "service_repetition_matches_library": services["matches"],
        "textures": live_result["textures"],
        "goals": [
            {"goal": f"every trial's live descriptor equals the offline one (<= {EQUAL_TOL:g})",
             "value": len(complete) / len(ids), "met": len(complete) == len(ids)},
            {"goal": "live curves equal the offline curves", "value": curves_diff,
             "met": curves_diff == 0.0},
            {"goal": "the service repetition equals the library", "value": services["matches"],
             "met": services["matches"]}],
        "seconds": time.perf_counter() - t_start,
    }
    return result


def write(result: dict[str, Any], out: Path) -> tuple[Path, Path]:
    """``<out>/real-live.json`` (atomically) and its figure."""
    from experiments.plots import live_offline_figure

    js = write_json(out, NAME, result)
    return js, live_offline_figure(result, out / f"{NAME}.png")


def _numbers(text: str) -> tuple[int, ...]:
    try:
        return tuple(parse_numbers(text, "selection"))
    except RecordingError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m experiments.real_live [--out DIR] [--reps N] [--seed S] [--rate R]``."""
    parser = argparse.ArgumentParser(prog="python -m experiments.real_live",
                                     description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results"))
    parser.add_argument("--reps", type=int, default=None, help="repetitions (default 50)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--rate", type=float, default=DEFAULT_RATE,
                        help=f"replay speed factor (default {DEFAULT_RATE:g})")
    parser.add_argument("--storage", choices=("sqlite3", "mcap"), default="sqlite3")
    parser.add_argument("--materials", type=_numbers, help="material indices, e.g. 1-4")
    parser.add_argument("--trials", type=_numbers, help="trial numbers, e.g. 1-5")
    parser.add_argument("--protocol", type=int, nargs=4, metavar=("PT", "PE", "NT", "NE"),
                        help="trials per prior material (train, test) and per new one")
    parser.add_argument("--quiet", action="store_true")
    args = parser.parse_args(argv)

    def _interrupt(_signum: int, _frame: FrameType | None) -> None:
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, _interrupt)  # stop as Ctrl-C does
    try:
        options = LiveOptions(args.rate, args.storage, args.materials, args.trials)
        result = run(args.out, args.seed, args.reps,
                     Protocol(*args.protocol) if args.protocol else None, options,
                     progress=not args.quiet)
    except (ExperimentError, RecordingError, BagError, OSError, TimeoutError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{NAME}: interrupted; the nodes and the player are stopped, nothing written",
              file=sys.stderr)
        return 130
    finally:
        signal.signal(signal.SIGTERM, previous)
    js, png = write(result, args.out)
    if not args.quiet:
        print(f"{NAME}: {result['trials_complete']}/{result['trials_total']} trials complete, "
              f"descriptor max |diff| {result['descriptor_max_abs_diff']}, service repetition "
              f"matches: {result['service_repetition_matches_library']}; "
              f"{result['seconds']:.0f} s -> {js}, {png}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
