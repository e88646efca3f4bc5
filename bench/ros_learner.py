"""The learner node's service round trips and memory, beside a Trigger node as the floor.

classify and Trigger calls are interleaved in blocks of 25 so both see the same load.
Given the large synthetic prior group of the prior_scale section, the node also loads it
through load_models and is measured again.
"""

# ruff: noqa: RUF001 -- the records are typeset (multiplication sign)

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
from texture_features.table import DescriptorTable
from transfer_learner.codec import decode, encode
from transfer_learner.learner import TransferLearner
from transfer_learner.store import save_state

from bench.common import quantiles, ratio, rss_mb
from bench.learning import Prepared
from bench.ros_bench import TRIGGER_SERVICE, Graph
from experiments.records import Record, num

LEARNER = "/transfer_learner/"


def save_big_learner(p: Prepared, model: Any, directory: Path) -> dict[str, Any]:
    """A learner state with the big synthetic prior group, saved with the library's store.

    The façade trains its 10 priors on the same standardised data as the synthetic
    group, so its support, kernel and C are the group's; its prior arrays are replaced
    by the group's and the state goes through the store's decoder (validated).
    """
    learner = TransferLearner()
    learner.train_priors(p.prior.X, [str(v) for v in p.prior.y], names=p.names)
    arrays, meta = encode(learner.snapshot())
    if not (np.allclose(arrays["priors.support"], model.support)
            and np.isclose(meta["priors"]["gamma"], model.kernel.gamma)
            and np.isclose(meta["priors"]["C"], model.C)):
        raise RuntimeError("the synthetic prior group does not share the façade's priors")
    arrays.update({"priors.alpha": model.alpha, "priors.bias": model.bias,
                   "priors.classes": np.asarray(model.classes, dtype=np.str_),
                   "priors.loo_auc": model.loo_auc, "priors.loo_auc_z": model.loo_auc_z})
    meta["priors"]["result"]["priors"] = list(model.classes)
    t0 = time.perf_counter()
    save_state(decode(arrays, meta), directory)
    return {"priors": model.n_classes, "save_s": time.perf_counter() - t0,
            "state_mb": sum(f.stat().st_size for f in directory.iterdir()) / 2**20,
            "bank_arrays_mb": sum(a.nbytes for a in (model.alpha, model.support, model.bias))
            / 2**20}


def round_trips(g: Graph, p: Prepared, calls: int, big: Any | None) -> dict[str, Any]:
    """classify and add_sample latency vs Trigger; learner RSS at 10 and (given big) many priors."""
    from std_srvs.srv import Trigger

    from tactile_interfaces.srv import AddSample, Classify, LoadModels, ResetTask, TrainPriors

    def task_stream() -> list[float]:
        """A new hybrid task, then the task stream through add_sample: ms per call."""
        g.call(ResetTask, LEARNER + "reset_task", method="hybrid")
        return g.timed_calls(AddSample, LEARNER + "add_sample", [AddSample.Request(
            values=p.new.X[i].tolist(), names=list(p.names), label=p.labels[i])
            for i in p.stream])

    X, n = p.new.X_test, len(p.prior.y)
    creq = [Classify.Request(values=X[i % X.shape[0]].tolist(), names=list(p.names))
            for i in range(calls)]
    treq = [Trigger.Request() for _ in range(calls)]
    out: dict[str, Any] = {"calls": calls, "learner_openblas_num_threads":
                           g.env().get("OPENBLAS_NUM_THREADS", "unset")}
    with g.session():
        learner = g.node_proc("transfer_learner", "transfer_learner_node", {})
        trigger = g.helper("trigger")
        table = DescriptorTable(
            values=p.prior.X, names=p.names, blocks=p.names,
            labels=tuple(str(v) for v in p.prior.y), trial_ids=np.arange(n),
            fingers=("ff,mf",) * n, missing_fraction=np.zeros(n), sources=("bench",) * n)
        g.call(TrainPriors, LEARNER + "train_priors",
               descriptor_file=str(table.save(g.workdir / "priors.npz")))
        add_ms = quantiles(task_stream())
        g.timed_calls(Classify, LEARNER + "classify", creq[:20])  # warm-up
        g.timed_calls(Trigger, TRIGGER_SERVICE, treq[:20])
        cls_t: list[float] = []
        trg_t: list[float] = []
        for start in range(0, calls, 25):
            cls_t += g.timed_calls(Classify, LEARNER + "classify", creq[start : start + 25])
            trg_t += g.timed_calls(Trigger, TRIGGER_SERVICE, treq[start : start + 25])
        c = out["classify_ms"] = quantiles(cls_t)
        t = out["trigger_floor_ms"] = quantiles(trg_t)
        out["rss_mb"] = {"learner_10_priors": rss_mb(learner.pid),
                         "floor_trigger_node": rss_mb(trigger.pid)}
        if big is not None:
            directory = g.workdir / "big-model"
            mp = out["many_priors"] = save_big_learner(p, big, directory)
            t0 = time.perf_counter()
            g.call(LoadModels, LEARNER + "load_models", timeout_s=120.0, directory=str(directory))
            mp["load_models_s"] = time.perf_counter() - t0
            adds = task_stream()
            mp["add_sample_ms"] = quantiles(adds)
            mp["first_repeat_add_sample_ms"] = adds[len(p.classes)]
            mp["classify_ms"] = quantiles(g.timed_calls(Classify, LEARNER + "classify",
                                                        creq[:100]))
            mp["rss_mb"], mp["peak_rss_mb"] = rss_mb(learner.pid), rss_mb(learner.pid, True)
    p50, p99 = ratio(c["median"], t["median"]), ratio(c["p99"], t["p99"])
    out["classify_over_floor_p50"], out["classify_over_floor_p99"] = p50, p99
    out["table"] = [{"call": label, "p50": q["median"], "p90": q["p90"], "p99": q["p99"]}
                    for label, q in (("classify", c), ("Trigger (floor, same executor type)", t),
                                     ("add_sample (the 120-sample task stream)", add_ms))]
    mine, bare = out["rss_mb"]["learner_10_priors"], out["rss_mb"]["floor_trigger_node"]
    out["records"] = [
        Record("classify service round trip", "–",
               f"p50 {num(c['median'])} ms, p99 {num(c['p99'])} ms",
               f"Trigger p50 {num(t['median'])} ms, p99 {num(t['p99'])} ms",
               f"{num(p50)}× (p50), {num(p99)}× (p99)").row(),
        Record("Learner node memory, 10 priors", "–", f"{num(mine)} MB",
               f"bare rclpy node (Trigger) {num(bare)} MB", f"{num(mine / bare)}×").row()]
    if big is not None:
        out["records"].append(Record(
            f"Learner node memory, {mp['priors']:,} priors (loaded via load_models)", "–",
            f"{num(mp['rss_mb'])} MB (peak {num(mp['peak_rss_mb'])} MB)",
            f"the bank's arrays: {num(mp['bank_arrays_mb'])} MB",
            f"{num(mp['rss_mb'] / mp['bank_arrays_mb'])}×").row())
    return out
