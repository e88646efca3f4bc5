"""docs/performance.md from results/bench.json: generated tables inside a hand-written template.

The template (bench/performance_template.md) holds the preamble and the analysis of
what limits each figure; every number in the document comes from the results, through
the ``{{name}}`` blocks below.
"""

# ruff: noqa: RUF001 -- the document is typeset (multiplication sign, dashes, Greek)

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from typing import Any

from bench.common import ROOT

TEMPLATE = ROOT / "bench" / "performance_template.md"


def num(x: Any, digits: int = 3) -> str:
    """A number with ``digits`` significant digits (thousands separated), or what it is."""
    if isinstance(x, str):
        return x
    if x is None:
        return "–"
    if isinstance(x, bool):
        return "yes" if x else "no"
    v = float(x)
    if v != v:
        return "n/a"
    if v == 0:
        return "0"
    if abs(v) >= 10**digits:
        return f"{v:,.0f}"
    text = f"{v:.{digits}g}"
    if "e" in text:
        text = f"{v:.{max(0, digits - 1)}f}" if abs(v) >= 1 else f"{v:.{digits}g}"
    return text


def pct(x: Any) -> str:
    """A fraction as a percentage."""
    return "–" if x is None or isinstance(x, str) else f"{100 * float(x):.1f} %"


def table(headers: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A markdown table."""
    out = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(out)


def verdict(met: Any) -> str:
    """Goal verdict cell."""
    if met is None:
        return "–"
    return "**met**" if met else "**missed**"


def _get(r: dict[str, Any], *path: str) -> Any:
    cur: Any = r
    for key in path:
        if not isinstance(cur, dict) or key not in cur:
            return None
        cur = cur[key]
    return cur


def _missing(r: dict[str, Any], section: str) -> str | None:
    if section in r.get("errors", {}):
        return f"*Not measured in the last run: {r['errors'][section]}*"
    if section not in r:
        return "*Not measured in the last run.*"
    return None


# -- blocks --------------------------------------------------------------------------------
def environment(r: dict[str, Any]) -> str:
    e = r.get("environment", {})
    m = r.get("meta", {})
    blas = "; ".join(f"{b.get('internal_api')} {b.get('version')} ({b.get('prefix')}, "
                     f"{b.get('num_threads')} thread(s), {b.get('architecture')})"
                     for b in e.get("blas", []))
    v = e.get("versions", {})
    quick = " (**quick mode: few repetitions, not for quoting**)" if m.get("quick") else ""
    dirty = " with uncommitted changes" if e.get("git_dirty") else ""
    lines = [
        f"- Run: {m.get('started_utc')} UTC, `{m.get('command')}`, {num(m.get('seconds'))} s "
        f"in total{quick}; commit {e.get('git_commit')}{dirty}.",
        f"- CPU: {e.get('cpu_model')}, {e.get('logical_cpus')} logical CPUs "
        f"({e.get('cpus_usable')} usable), {e.get('memory_gb')} GB RAM, "
        f"Linux {e.get('kernel')}.",
        f"- Load average (1, 5, 15 min) at the start {e.get('loadavg_start')}, at the end "
        f"{e.get('loadavg_end')}: the machine is shared, so wall times include other "
        "processes' interference; contenders were interleaved so they share it.",
        f"- Threads: OPENBLAS_NUM_THREADS={e.get('openblas_num_threads')} in the bench process "
        f"(library and scikit-learn alike); BLAS as threadpoolctl reports it: {blas}.",
        f"- Python {e.get('python')}, numpy {v.get('numpy')}, scipy {v.get('scipy')}, "
        f"scikit-learn {v.get('scikit-learn')}, threadpoolctl {v.get('threadpoolctl')}, "
        f"rclpy {v.get('rclpy')} ({e.get('rmw_implementation')}).",
    ]
    d = r.get("data")
    if d:
        lines.append(
            f"- Data: simulated default descriptors (dimension {d['descriptor_dim']}) of the "
            f"paper's 10 prior objects ({d['prior_train']} training / {d['prior_test']} test "
            f"trials) and 12 new objects ({d['new_train']} / {d['new_test']}), generated in "
            f"{num(d['seconds_to_generate'])} s.")
    return "\n".join(lines)


def summary_rows(r: dict[str, Any]) -> list[list[str]]:
    """One row per figure: item, goal, measured, peer/floor, ratio, verdict."""
    rows: list[list[str]] = []
    sc = r.get("simulator_core")
    if sc:
        g = sc["generate_trial"]
        rows.append(["Simulator core, 5 fingers (AC3)", "≥ 50× real time",
                     f"{num(g['x_realtime_median'])}× real time (CPU, median round)",
                     "real time (1×)", f"{num(g['x_realtime_median'])}×",
                     verdict(sc["goal_met"])])
    fc = r.get("features_core")
    if fc:
        d = [x for x in fc["rows"] if x["config"] == "default"]
        worst = max(d, key=lambda x: x["cpu_ms"])
        floor = next(x for x in fc["rows"] if x["config"].startswith("textbook")
                     and x["fingers"] == worst["fingers"])
        rows.append(["Descriptor core, 8 s trial (AC4)", "≤ 1 ms per trial per finger",
                     f"{num(worst['cpu_ms'])} ms CPU (best wall batch {num(worst['best_ms'])} "
                     f"ms; {worst['fingers']} finger, default blocks)",
                     f"textbook numpy Hjorth of PAC + electrodes: {num(floor['cpu_ms'])} ms",
                     f"{num(worst['cpu_ms'] / floor['cpu_ms'])}× the floor",
                     verdict(fc["goal_met"])])
    ou = r.get("online_update")
    if ou:
        sgd = ou["sklearn_sgd_partial_fit"]["median_of_repeat_medians_us"]
        for key, label in (("hybrid", "Online update, hybrid"),
                           ("no_transfer_pa", "Online update, no-transfer PA")):
            x = ou[key]
            rows.append([label, "≥ 50× faster than SGDClassifier.partial_fit",
                         f"{num(x['median_of_repeat_medians_us'])} µs",
                         f"partial_fit {num(sgd)} µs", f"{num(x['speedup_vs_sgd'])}× faster",
                         verdict(x["goal_met"])])
    ts = r.get("transfer_step")
    if ts:
        rows.append(["Transfer step (Multi-KT, 12 classes, 10 priors, to t = 10)", "≤ 5 ms",
                     f"{num(ts['core_ms']['median'])} ms (library); "
                     f"{num(ts['facade_add_sample_ms']['median'])} ms via add_sample",
                     "paper: 360 ms (i7-4510U)", f"{num(ts['speedup_vs_paper'])}× faster",
                     verdict(ts["goal_met"])])
    tg = r.get("task_growth")
    if tg:
        big = str(max(tg["sizes"]))
        cap, every = tg["results"][big]["refit_capped"], tg["results"][big]["refit_every_sample"]
        rows.append([f"add_sample at n = {big} task samples (refit default)", "–",
                     f"{num(cap['mean_ms'])} ms mean, {num(cap['max_ms'])} ms worst "
                     f"(refit_max_samples {tg['cap']})",
                     f"refit at every sample: {num(every['median_ms'])} ms",
                     f"{num(every['median_ms'] / cap['mean_ms'])}× less on average", "–"])
    pt = r.get("prior_training")
    if pt:
        a, k = pt["lssvm_loo"], pt["sklearn_kernelridge_gridsearchcv"]
        rows.append(["Prior training + (γ, C) search, 10 priors × 30", "faster, ≥ accuracy",
                     f"{num(a['seconds']['median'])} s, test accuracy {pct(a['test_accuracy'])}",
                     f"KernelRidge+GridSearchCV {num(k['seconds']['median'])} s, "
                     f"{pct(k['test_accuracy'])}", f"{num(a['speedup_vs_sklearn'])}× faster",
                     verdict(a["goal_met"])])
    ps = r.get("prior_scale")
    if ps:
        last = ps["rows"][-1]
        floor_ms = 1e3 * last["evaluate_all_priors_floor_s"]["median"]
        acc = [x for x in ps["rows"] if "accuracy_t1_exhaustive" in x]
        worst_gap = min((x["accuracy_top50_minus_exhaustive"] for x in acc), default=None)
        rows.append([f"Prior selection, {last['priors']:,} priors", "< 1 s, no accuracy loss",
                     f"{num(1e3 * last['select_top50_s']['median'])} ms; accuracy − exhaustive "
                     f"≥ {pct(worst_gap)} at every size",
                     f"evaluating all priors once: {num(floor_ms)} ms",
                     f"{num(last['select_over_floor'])}× the floor", verdict(ps["goal_met"])])
    ros = r.get("ros") or {}
    le = ros.get("learner") or {}
    if "classify_ms" in le:
        rows.append(["classify service round trip", "–",
                     f"p50 {num(le['classify_ms']['median'])} ms, p99 "
                     f"{num(le['classify_ms']['p99'])} ms",
                     f"Trigger p50 {num(le['trigger_floor_ms']['median'])} ms, p99 "
                     f"{num(le['trigger_floor_ms']['p99'])} ms",
                     f"{num(le['classify_over_floor_p50'])}× (p50), "
                     f"{num(le['classify_over_floor_p99'])}× (p99)", "–"])
    de = ros.get("descriptors") or {}
    for key, label in (("shipped", "as shipped (grace_s 0.01)"), ("grace_0", "grace_s 0")):
        x = de.get(key) or {}
        if x.get("trials"):
            floor = _get(le, "trigger_floor_ms", "median")
            med = x["from_end_event_receipt_ms"]["median"]
            rows.append([f"Descriptor latency from trial end, {label} (AC4)", "≤ 20 ms",
                         f"p50 {num(med)} ms, p99 {num(x['from_end_event_receipt_ms']['p99'])}"
                         f" ms ({x['trials']} trials)",
                         f"Trigger round trip {num(floor)} ms",
                         f"{num(med / floor) if floor else '–'}×", verdict(x.get("goal_met"))])
    st = ros.get("stream") or {}
    if "simulator" in st:
        s, f = st["simulator"], st["floor_trivial_publisher"]
        rows.append(["Simulator /rh/tactile at time_scale 1 (AC3)", "100 ± 2 Hz (AC4 of issue 3)",
                     f"{num(s['rate_hz'])} Hz, interval σ {num(s['interval_ms_std'])} ms, "
                     f"lost {num(s['lost'])}",
                     f"trivial 100 Hz publisher: {num(f['rate_hz'])} Hz, σ "
                     f"{num(f['interval_ms_std'])} ms",
                     f"jitter {num(st['jitter_over_floor'])}× the floor",
                     verdict(abs(s["rate_hz"] - 100.0) <= 2.0)])
        rows.append(["Simulator CPU at 100 Hz (AC3)", "–", pct(s["publisher_cpu_share"]) +
                     " of one core", f"trivial publisher {pct(f['publisher_cpu_share'])}",
                     f"{num(st['cpu_over_floor'])}×", "–"])
    sw = ros.get("time_scale") or {}
    if "rows" in sw:
        rows.append(["Highest time_scale without loss (AC3)", "–",
                     f"{num(sw['highest_sustained'])}× (sensor-QoS subscriber, no stamp gaps)",
                     "time_scale 1", f"{num(sw['highest_sustained'])}×", "–"])
    if "cpu_share" in de:
        c = de["cpu_share"]
        rows.append(["Feature node CPU, 100 Hz × 5 fingers", "–", pct(c["feature_node"]),
                     f"do-nothing subscriber {pct(c['floor_sink'])}",
                     f"{num(de['feature_cpu_over_floor'])}×", "–"])
    if "rss_mb" in le:
        mine, bare = le["rss_mb"]["learner_10_priors"], le["rss_mb"]["floor_trigger_node"]
        rows.append(["Learner node memory, 10 priors", "–", f"{num(mine)} MB",
                     f"bare rclpy node (Trigger) {num(bare)} MB", f"{num(mine / bare)}×", "–"])
    mp = le.get("many_priors")
    mem = ros.get("in_process_memory")
    if mp and mem:
        rows.append([f"Learner node memory, {mp['priors']:,} priors (loaded via load_models)", "–",
                     f"{num(mp['rss_mb'])} MB (peak {num(mp['peak_rss_mb'])} MB)",
                     f"the bank's arrays: {num(mem['bank_arrays_mb'])} MB",
                     f"{num(mp['rss_mb'] / mem['bank_arrays_mb'])}×", "–"])
    ld = r.get("load") or {}
    for x in _get(ld, "sim_time", "rows") or []:
        if x["config"] in ("sim_time", "shipped"):
            floor = next((y for y in ld["sim_time"]["rows"] if y["config"] == "shipped"), x)
            old = ld["sim_time"]["rows"][-1]["total_cpu_share"]
            rows.append([f"Graph CPU at time_scale 4, {x['label']}", "< 80 % of one core",
                         pct(x["total_cpu_share"]), f"/clock every frame: {pct(old)}",
                         f"{num(x['total_cpu_share'] / floor['total_cpu_share'])}× as shipped",
                         verdict(x["total_cpu_share"] < ld["sim_time"]["goal_cpu_share"])])
    bz = ld.get("busy") or {}
    if "lost_trials" in bz:
        rows.append(["Trials lost on a busy machine (recorder + a core spinning)", "0",
                     f"{bz['lost_trials']} of {bz['explorations_requested']}",
                     f"{bz['replies_lost_and_retried']} replies lost and retried", "–",
                     verdict(bz["goal_met"])])
    return rows


def summary(r: dict[str, Any]) -> str:
    return table(["Figure", "Goal", "Measured", "Peer / floor (same run)", "Ratio", "Verdict"],
                 summary_rows(r))


def summary_text(r: dict[str, Any]) -> str:
    """The summary as plain lines for the terminal."""
    return "\n".join(f"  {row[0]}: {row[2]} | {row[3]} | {row[4]} {row[5]}".replace("**", "")
                     for row in summary_rows(r))


def _profile_table(prof: dict[str, Any] | None, which: str, n: int) -> str:
    if not prof:
        return ""
    rows = [[f"`{x['function']}`", num(x["calls"]), num(x["tottime_ms"] * 1e3),
             num(x["cumtime_ms"] * 1e3), pct(x["tottime_share"])] for x in prof[which][:n]]
    head = (f"cProfile, {prof['runs']} calls, {num(prof['profiled_ms_per_call'])} ms per call "
            "under the profiler (µs below are per call, inflated by the profiler; read the "
            "shares):\n\n")
    return head + table(["function", "calls", "own µs", "incl. µs", "own share"], rows)


def simulator(r: dict[str, Any]) -> str:
    miss = _missing(r, "simulator_core")
    if miss:
        return miss
    sc = r["simulator_core"]
    g, st = sc["generate_trial"], sc["stream_tick"]
    rows = [["generate_trial (whole trial, 5 BioTacs, joints)", f"{num(g['trial_s'])} s trial",
             f"{num(g['cpu_ms_per_trial_median'])} ms CPU (median round)",
             f"{num(g['x_realtime_median'])}× (best round {num(g['x_realtime_best'])}×, wall "
             f"{num(g['x_realtime_wall'])}×)"],
            ["ExplorationScheduler.tick (100 Hz stream incl. trials)", "10 ms of stream",
             f"{num(st['us_per_tick'])} µs CPU", f"{num(st['x_realtime'])}×"]]
    return table(["What", "Simulated", "Cost", "× real time"], rows)


def ros_stream(r: dict[str, Any]) -> str:
    miss = _missing(r, "ros")
    if miss:
        return miss
    ros = r["ros"]
    st = ros.get("stream") or {}
    parts = []
    if "simulator" in st:
        s, f = st["simulator"], st["floor_trivial_publisher"]
        keys = [("rate_hz", "rate (Hz)", num), ("interval_ms_median", "interval median (ms)", num),
                ("interval_ms_std", "interval σ (ms)", num),
                ("interval_ms_p99_abs_dev", "p99 of abs(interval − 10 ms) (ms)", num),
                ("lateness_ms_median", "receipt − stamp, median (ms)", num),
                ("lateness_ms_p99", "receipt − stamp, p99 (ms)", num),
                ("lost", "frames lost (stamp gaps)", num),
                ("publisher_cpu_share", "publisher CPU (share of one core)", pct),
                ("subscriber_cpu_share", "bench subscriber CPU", pct),
                ("publisher_rss_mb", "publisher RSS (MB)", num)]
        parts.append(f"Window {num(s['window_s'])} s after a 1 s warm-up, received by a "
                     "sensor-QoS subscriber in the bench process.\n\n" + table(
                         ["", "biotac_sim_node", "trivial 100 Hz publisher (floor)"],
                         [[label, fmt(s[k]), fmt(f[k])] for k, label, fmt in keys]))
        probe = s.get("reliable_subscriber")
        if probe:
            parts.append(
                f"A RELIABLE subscriber of /rh/tactile on the same run received "
                f"{probe['received']} messages and saw {probe['incompatible_qos_events']} "
                "requested-incompatible-QoS event(s): the stream is best effort (sensor QoS), "
                "and DDS does not match a reliable reader with a best-effort writer. Loss is "
                "therefore counted with a sensor-QoS subscriber, from gaps in the header "
                "stamps (consecutive frames are 10 ms of simulated time apart).")
    sw = ros.get("time_scale") or {}
    if "rows" in sw:
        rows = [[num(x["time_scale"]), num(100 * x["time_scale"]), num(x["rate_hz"]),
                 num(x["sim_seconds_per_wall_second"]), num(x["lost"]),
                 pct(x["publisher_cpu_share"]), pct(x["subscriber_cpu_share"]),
                 "yes" if x["sustained"] else "no"] for x in sw["rows"]]
        parts.append(
            "Sweep (one simulator start per time_scale; stops after two misses in a row). "
            "Sustained = no stamp gaps and the stamps advance at ≥ 98 % of time_scale × wall "
            f"time. Highest sustained: **{num(sw['highest_sustained'])}×**.\n\n" + table(
                ["time_scale", "target Hz", "received Hz", "sim s per wall s", "lost",
                 "simulator CPU", "subscriber CPU", "sustained"], rows))
    prof = _get(ros, "node_profiles", "simulator")
    if prof:
        parts.append(
            f"In-process cost per 10 ms tick (same node class, nobody subscribed): library "
            f"tick {num(prof['library_tick_us'])} µs, tick + message building + publish "
            f"{num(prof['tick_and_publish_us'])} µs, so one core bounds the node at about "
            f"{num(prof['max_time_scale_one_core'])}× real time before the executor's own "
            "overhead.\n\n" + _profile_table(prof["profile"], "top_tottime", 10))
    return "\n\n".join(parts)


def features(r: dict[str, Any]) -> str:
    miss = _missing(r, "features_core")
    if miss:
        return miss
    fc = r["features_core"]
    floor = {x["fingers"]: x for x in fc["rows"] if x["config"].startswith("textbook")}
    rows = [[x["config"], str(x["fingers"]), num(x["cpu_ms"]), num(x["best_ms"]),
             num(x["median_ms"]), f"{num(x['cpu_ms'] / floor[x['fingers']]['cpu_ms'])}×"]
            for x in fc["rows"]]
    out = (f"{fc['frames']} frames ({num(fc['trial_s'])} s), {fc['reps']} calls per row in "
           "batches of 10; ms per trial per finger. The goal is checked on the CPU time.\n\n"
           + table(["blocks", "fingers", "CPU", "best wall batch", "median wall batch",
                    "CPU over the floor"], rows))
    out += "\n\nDefault blocks, 1 finger: " + _profile_table(
        fc.get("profile_default_1_finger"), "top_tottime", 8)
    return out


def feature_node(r: dict[str, Any]) -> str:
    de = _get(r, "ros", "descriptors")
    if not de or "cpu_share" not in de:
        return _missing(r, "ros") or f"*Not measured: {_get(de or {}, 'error')}*"
    c, m = de["cpu_share"], de["rss_mb"]
    rows = [["texture_features_node (as shipped)", pct(c["feature_node"]), num(m["feature_node"])],
            ["texture_features_node, grace_s 0", pct(c["feature_node_grace0"]),
             num(m["feature_node_grace0"])],
            ["do-nothing sensor-QoS subscriber (floor)", pct(c["floor_sink"]),
             num(m["floor_sink"])],
            ["biotac_sim_node (1 s slides)", pct(c["simulator"]), num(m["simulator"])]]
    out = (f"All four processes at once, {num(de['window_s'])} s window, simulator at "
           "time_scale 1 with 1 s slides and 0.3 s rests.\n\n" +
           table(["process", "CPU (share of one core)", "RSS (MB)"], rows))
    lat = []
    for key, label in (("shipped", "as shipped, grace_s 0.01"), ("grace_0", "grace_s 0")):
        x = de.get(key) or {}
        if not x.get("trials"):
            continue
        a, b, t = (x["from_end_event_receipt_ms"], x["from_end_stamp_ms"],
                   x["end_event_transit_ms"])
        lat.append([label, str(x["trials"]), f"{num(a['median'])} / {num(a['p99'])}",
                    f"{num(b['median'])} / {num(b['p99'])}",
                    f"{num(t['median'])} / {num(t['p99'])}"])
    if lat:
        out += ("\n\nLatency per trial (p50 / p99, ms): from the bench client's receipt of the "
                "ExplorationTrial end event to its receipt of the TextureDescriptor; from the "
                "end event's header stamp (its due time) to the descriptor's receipt; and the "
                "end event's own transit (stamp → receipt, the simulator's lateness plus one "
                "hop).\n\n" + table(["feature node", "trials", "end event → descriptor",
                                     "end stamp → descriptor", "end event transit"], lat))
    prof = _get(r, "ros", "node_profiles", "feature_node")
    if prof:
        out += (f"\n\nIn-process cost of the node's frame callback (same class, fed the "
                f"simulator's messages): {num(prof['us_per_frame'])} µs per frame, "
                f"{prof['descriptors']} descriptors computed on the way.\n\n"
                + _profile_table(prof["profile"], "top_tottime", 8))
    return out


def online(r: dict[str, Any]) -> str:
    miss = _missing(r, "online_update")
    if miss:
        return miss
    ou = r["online_update"]
    rows = []
    for key, label in (("hybrid", "HybridLearner.learn_one (PA step on x′ = (φ, σ))"),
                       ("no_transfer_pa", "KernelPA.learn_one (RBF)"),
                       ("sklearn_sgd_partial_fit", "SGDClassifier(hinge, pa1).partial_fit")):
        x = ou[key]
        q = x["pooled_us"]
        rows.append([label, num(x["median_of_repeat_medians_us"]), num(q["p10"]), num(q["p90"]),
                     num(q["p99"]), f"{num(x['speedup_vs_sgd'])}×" if "speedup_vs_sgd" in x
                     else "1×", pct(ou["accuracy_after_t10"][key])])
    return (f"{ou['classes']} classes, descriptor dimension {ou['descriptor_dim']}; each of "
            f"{ou['repeats']} repetitions replays the stream and times the "
            f"{ou['updates_per_repeat']} updates of t = 2..10 one by one (the first sample of "
            "each class, and Multi-KT, untimed).\n\n" + table(
                ["update", "median of repeat medians (µs)", "p10", "p90", "p99",
                 "speed vs partial_fit", "test accuracy after t = 10"], rows))


def transfer(r: dict[str, Any]) -> str:
    miss = _missing(r, "transfer_step")
    if miss:
        return miss
    ts = r["transfer_step"]
    seg = ts["core_segments_median_ms"]
    rows = [["library (HybridLearner.learn_one × 120)", num(ts["core_ms"]["median"]),
             num(ts["core_ms"]["p10"]), num(ts["core_ms"]["p90"]),
             f"{num(ts['speedup_vs_paper'])}×"],
            ["library, process CPU time", num(seg.get("cpu")), "", "", ""],
            ["façade (TransferLearner.add_sample × 120: standardise, predict, learn)",
             num(ts["facade_add_sample_ms"]["median"]), num(ts["facade_add_sample_ms"]["p10"]),
             num(ts["facade_add_sample_ms"]["p90"]), f"{num(ts['facade_speedup_vs_paper'])}×"]]
    out = (f"{ts['samples']} samples ({ts['classes']} classes × t = 1..10), {ts['priors']} "
           f"priors, {ts['repeats']} interleaved repetitions; ms.\n\n" + table(
               ["path", "median", "p10", "p90", "vs the paper's 360 ms"], rows))
    out += ("\n\nLibrary path, median of each segment: "
            f"first sample of each class {num(seg['first_samples'])} ms, Multi-KT "
            f"{num(seg['multikt'])} ms, 108 PA updates {num(seg['updates'])} ms.")
    b = ts.get("breakdown_us")
    if b:
        glue = ts["core_segments_median_ms"]["updates"] * 1e3 / 108 - (
            b["validate_input_us"] + b["prior_row_us"] + b["kernel_row_mid_stream_us"])
        install = seg["multikt"] * 1e3 - (b["fit_multikt_us"] + b["multikt_prior_outputs_us"]
                                          + b["multikt_kernel_matrix_us"])
        rows = [
            ["one PA update (108 per step)", "input validation (as_vector)",
             num(b["validate_input_us"])],
            ["", "the 10 priors on the sample (PriorBank.decision_row)", num(b["prior_row_us"])],
            ["", "kernel row against the stored samples (mid-stream)",
             num(b["kernel_row_mid_stream_us"])],
            ["", "the learner's own glue (remainder: scores, PA coefficients, storing)",
             num(glue)],
            ["Multi-KT (once)", "priors on the 12 first samples",
             num(b["multikt_prior_outputs_us"])],
            ["", "their kernel matrix", num(b["multikt_kernel_matrix_us"])],
            ["", "fit_multikt without the λ search",
             num(b["fit_multikt_without_lambda_search_us"])],
            ["", "the λ search (projected subgradient)",
             num(b["fit_multikt_us"] - b["fit_multikt_without_lambda_search_us"])],
            ["", "installing the class models (remainder)", num(install)]]
        out += ("\n\nEach piece timed alone with the public APIs (µs; remainders are the "
                "segment median minus the timed pieces):\n\n" + table(["segment", "piece", "µs"],
                                                                        rows))
    it = ts.get("lambda_iterations")
    if it:
        rows = [[num(x["max_iter"]), num(x["fit_multikt_ms"]), num(x["loo_loss"], 5),
                 pct(x["accuracy_t1"])] for x in it]
        out += ("\n\nThe λ search's iteration budget (MultiKTConfig.max_iter; default 50), on "
                "the same 10 draws of the first samples: fit_multikt time, summed LOO hinge "
                "loss reached, test accuracy at t = 1.\n\n" + table(
                    ["max_iter", "fit_multikt ms", "LOO loss", "accuracy t = 1"], rows))
    prof = ts.get("profile")
    if prof:
        out += "\n\nWhere the time goes (own time): " + _profile_table(prof, "top_tottime", 12)
        out += "\n\nLibrary functions by inclusive time: " + _profile_table(
            prof, "top_cumtime", 10)
    return out


def task_growth(r: dict[str, Any]) -> str:
    miss = _missing(r, "task_growth")
    if miss:
        return miss
    tg = r["task_growth"]
    names = {"refit_capped": f"refit, capped at {tg['cap']} (default)",
             "refit_every_sample": "refit at every sample (no cap)",
             "pa_steps": "the paper's PA-I steps"}
    rows = []
    for n in tg["sizes"]:
        for key, label in names.items():
            x = tg["results"][str(n)][key]
            rows.append([str(n), label, num(x["mean_ms"]), num(x["median_ms"]),
                         num(x["max_ms"]), str(x["samples_timed"])])
    return (f"Predict then learn one sample (what `add_sample` does) once the task holds n "
            f"samples; the hybrid library (`HybridLearner`), 12 classes, 10 priors; beyond "
            f"the cap Multi-KT re-runs when the task grew by {pct(tg['growth'])}; ms.\n\n"
            + table(["n", "learner", "mean", "median", "max", "samples timed"], rows))


def prior_training(r: dict[str, Any]) -> str:
    miss = _missing(r, "prior_training")
    if miss:
        return miss
    pt = r["prior_training"]
    rows = []
    for key, label in (("lssvm_loo", "LSSVMGridSearch, exact LOO (default)"),
                       ("lssvm_kfold", "LSSVMGridSearch, stratified 5-fold"),
                       ("sklearn_kernelridge_gridsearchcv",
                        "KernelRidge in GridSearchCV, same 5 folds")):
        x = pt[key]
        rows.append([label, num(x["seconds"]["median"]), num(x["seconds"]["p90"]),
                     f"{num(x['speedup_vs_sklearn'])}×" if "speedup_vs_sklearn" in x else "1×",
                     pct(x["test_accuracy"]), pct(x["chosen"]["selection_accuracy"]),
                     num(x["chosen"]["gamma"]), num(x["chosen"]["C"])])
    g = pt["grid"]
    return (f"{pt['samples']} standardised descriptors of {pt['priors']} priors; grid of "
            f"{g['points']} points: γ = median heuristic × 2^-4..2^3, C = "
            f"{', '.join(num(c) for c in g['cs'])} (KernelRidge alpha = 1/C: the same "
            "ridge, without the LS-SVM bias). One-vs-all ±1 targets, argmax accuracy, "
            f"n_jobs=1; {pt['repeats']} interleaved repetitions. Test accuracy on the "
            "priors' 20 held-out trials each.\n\n" + table(
                ["contender", "median s", "p90 s", "speed", "test accuracy",
                 "selection accuracy", "γ chosen", "C chosen"], rows))


def prior_scale(r: dict[str, Any]) -> str:
    miss = _missing(r, "prior_scale")
    if miss:
        return miss
    ps = r["prior_scale"]
    rows = []
    for x in ps["rows"]:
        rows.append([f"{x['priors']:,}", f"{x['eligible']:,}", num(x["bank_mb"]),
                     num(1e3 * x["select_top50_s"]["median"]),
                     num(1e3 * x["evaluate_all_priors_floor_s"]["median"]),
                     f"{num(x['select_over_floor'])}×", num(x["select_peak_alloc_mb"]),
                     num(1e3 * x["select_exhaustive_s"]["median"]) if "select_exhaustive_s" in x
                     else "not run", pct(x["accuracy_t1_top50"]),
                     pct(x.get("accuracy_t1_exhaustive")),
                     pct(x.get("paper_accuracy_t1_top50")),
                     pct(x.get("paper_accuracy_t1_exhaustive"))])
    out = (f"How the priors are made: {ps['how']} ({num(ps['synthesis_s'])} s for all). "
           f"Selection = the hybrid learner's Multi-KT on the first sample of each of the 12 new "
           f"classes (top_k = 50 pre-selection, the default), {ps['timing_repeats']} timed "
           f"repetitions, with the shipped hybrid (`LearnerConfig().hybrid`: λ radius 0.25); "
           f"accuracy = test accuracy right after it (t = 1), mean over "
           f"{ps['task_draws']} draws of the first samples; exhaustive = the same with "
           "top_k = None (every eligible prior a candidate); the paper's columns repeat the "
           "accuracy with the paper's hybrid (`HybridConfig()`: radius 1). Eligible = passes "
           "the default reliability filter (own LOO AUC ≥ 0.8, z ≥ 3).\n\n" + table(
               ["priors", "eligible", "bank MB", "select ms (top-50)", "floor: evaluate all ms",
                "over floor", "peak alloc MB", "exhaustive ms", "accuracy top-50",
                "accuracy exhaustive", "paper's: top-50", "paper's: exhaustive"], rows))
    mem = _get(r, "ros", "in_process_memory")
    mp = _get(r, "ros", "learner", "many_priors")
    extra = [f"Bench process RSS before the synthesis {num(ps['rss_mb_before'])} MB, with the "
             f"100,000-prior group {num(ps['rss_mb_with_100k_bank'])} MB."]
    if mem:
        extra.append(f"Its arrays (support, α, b) are {num(mem['bank_arrays_mb'])} MB.")
    if mp:
        extra.append(
            f"The learner node itself, given the {mp['priors']:,} priors through "
            f"`load_models` ({num(mp['state_mb'])} MB saved state, saved in "
            f"{num(mp['save_s'])} s, loaded in {num(mp['load_models_s'])} s): RSS "
            f"{num(mp['rss_mb'])} MB (peak {num(mp['peak_rss_mb'])} MB); add_sample p50 "
            f"{num(mp['add_sample_ms']['median'])} ms, the one that runs Multi-KT over all "
            f"priors {num(mp['first_repeat_add_sample_ms'])} ms; classify p50 "
            f"{num(mp['classify_ms']['median'])} ms, p99 {num(mp['classify_ms']['p99'])} ms.")
    return out + "\n\n" + " ".join(extra)


def learner_ros(r: dict[str, Any]) -> str:
    miss = _missing(r, "ros")
    if miss:
        return miss
    parts = []
    for key in ("learner", "learner_blas1"):
        le = _get(r, "ros", key)
        if not le or "classify_ms" not in le:
            if le and "error" in le:
                parts.append(f"*{key}: not measured: {le['error']}*")
            continue
        rows = [["classify", num(le["classify_ms"]["median"]), num(le["classify_ms"]["p90"]),
                 num(le["classify_ms"]["p99"])],
                ["Trigger (floor, same executor type)", num(le["trigger_floor_ms"]["median"]),
                 num(le["trigger_floor_ms"]["p90"]), num(le["trigger_floor_ms"]["p99"])],
                ["add_sample (the 120-sample task stream)", num(le["add_sample_ms"]["median"]),
                 num(le["add_sample_ms"]["p90"]), num(le["add_sample_ms"]["p99"])],
                ["TransferLearner.classify in-process (no ROS)",
                 num(le["library_classify_ms"]["median"]),
                 num(le["library_classify_ms"]["p90"]), num(le["library_classify_ms"]["p99"])]]
        parts.append(
            f"Learner node with OPENBLAS_NUM_THREADS={le['learner_openblas_num_threads']}: "
            f"{le['calls']} classify and Trigger calls, interleaved in blocks of 25; ms. "
            f"classify/Trigger: {num(le['classify_over_floor_p50'])}× at p50, "
            f"{num(le['classify_over_floor_p99'])}× at p99. RSS: learner "
            f"{num(le['rss_mb']['learner_10_priors'])} MB with 10 priors, bare Trigger node "
            f"{num(le['rss_mb']['floor_trigger_node'])} MB.\n\n"
            + table(["call", "p50", "p90", "p99"], rows))
    h = _get(r, "ros", "node_profiles", "learner_classify_handler")
    le = _get(r, "ros", "learner")
    if h and le and "classify_ms" in le:
        rest = (le["classify_ms"]["median"] - le["trigger_floor_ms"]["median"]
                - h["handler_ms"]["median"])
        parts.append(
            f"The node's classify handler called directly in-process (lock, conversion, "
            f"library, response fields; no transport): p50 {num(h['handler_ms']['median'])} ms, "
            f"p99 {num(h['handler_ms']['p99'])} ms; building the request message "
            f"{num(h['build_request_ms'])} ms. So of the classify p50, the Trigger floor "
            f"is {num(le['trigger_floor_ms']['median'])} ms, the handler "
            f"{num(h['handler_ms']['median'])} ms, and {num(rest)} ms is left for moving the "
            "larger messages and the learner node's busier executor (not decomposed "
            "further).\n\n" + _profile_table(h["profile"], "top_tottime", 8))
    imp = _get(r, "ros", "import_rss_mb")
    if imp:
        parts.append("RSS of a fresh Python process after imports (MB), for where node memory "
                     "goes:\n\n" + table(["imports", "RSS MB"],
                                          [[k, num(v)] for k, v in imp.items()]))
    return "\n\n".join(parts)


def load(r: dict[str, Any]) -> str:
    """The graph at time_scale 4: CPU by sim-time configuration, and trials on a busy machine."""
    miss = _missing(r, "load")
    if miss:
        return miss
    parts = []
    st = _get(r, "load", "sim_time") or {}
    if "rows" in st:
        rows = [[x["label"], pct(x["cpu_share"]["simulator"]), pct(x["cpu_share"]["feature_node"]),
                 pct(x["cpu_share"]["learner"]), f"**{pct(x['total_cpu_share'])}**",
                 num(x["clock_hz_received"]), num(x["sim_seconds_per_wall_second"]),
                 f"{x['descriptors']} ({x['descriptors_with_lost_frames']})"]
                for x in st["rows"]]
        parts.append(
            f"Simulator + feature node + learner at time_scale {num(st['time_scale'])}, short "
            f"trials streaming, CPU from /proc over {num(st['rows'][0]['window_s'])} s per "
            f"configuration (goal: below {pct(st['goal_cpu_share'])} of one core in total):\n\n"
            + table(["configuration", "simulator", "feature node", "learner", "total",
                     "/clock Hz received", "sim s per wall s",
                     "descriptors (with lost frames)"], rows)
            + f"\n\nGoal with the feature node and the learner on sim time: "
            f"{verdict(st.get('goal_met_sim_time'))}; as shipped: "
            f"{verdict(st.get('goal_met_shipped'))}.")
    elif st:
        parts.append(f"*Sim-time CPU not measured: {st.get('error')}*")
    b = _get(r, "load", "busy") or {}
    if "descriptors_received" in b:
        cpu = ", ".join(f"{k.replace('_', ' ')} {pct(v)}" for k, v in b["cpu_share"].items())
        parts.append(
            f"Busy machine: the graph at time_scale {num(st.get('time_scale', 4.0))} with the "
            f"bag recorder and a process spinning a core, {b['explorations_requested']} "
            f"explorations requested through `/biotac_sim/explore` (three in flight, each with "
            f"a request_id, sent again on a lost reply) in {num(b['wall_s'])} s: "
            f"**{b['descriptors_received']} descriptors received, {b['lost_trials']} trials "
            f"lost** ({verdict(b['goal_met'])}; goal 0); {b['descriptors_with_lost_frames']} "
            f"descriptors counted lost frames; {b['replies_lost_and_retried']} replies were "
            f"lost and retried, {b['refused']} requests refused; the learner collected "
            f"{b['learner_prior_samples']} prior samples. CPU shares: {cpu}.")
    elif b:
        parts.append(f"*Busy-machine run not measured: {b.get('error')}*")
    return "\n\n".join(parts)


BLOCKS: dict[str, Callable[[dict[str, Any]], str]] = {
    "environment": environment, "summary": summary, "simulator": simulator,
    "ros_stream": ros_stream, "features": features, "feature_node": feature_node,
    "online": online, "transfer": transfer, "task_growth": task_growth,
    "prior_training": prior_training,
    "prior_scale": prior_scale, "learner_ros": learner_ros, "load": load,
}


def render(results: dict[str, Any]) -> str:
    """The whole document: the template with every ``{{block}}`` filled in."""
    text = TEMPLATE.read_text()

    def fill(m: re.Match[str]) -> str:
        name = m.group(1)
        if name not in BLOCKS:
            raise KeyError(f"{TEMPLATE.name}: unknown block {{{{{name}}}}}")
        try:
            return BLOCKS[name](results)
        except (KeyError, TypeError, ZeroDivisionError) as exc:
            return f"*Block {name} could not be rendered: {type(exc).__name__}: {exc}*"

    return re.sub(r"\{\{(\w+)\}\}", fill, text)


def main() -> int:
    """Re-render docs/performance.md from results/bench.json (after editing the template)."""
    import json

    results = json.loads((ROOT / "results" / "bench.json").read_text())
    (ROOT / "docs" / "performance.md").write_text(render(results))
    print("wrote docs/performance.md")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
