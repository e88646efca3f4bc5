"""Shared pieces of the benchmarks: timing, statistics, /proc readers, the environment record."""

from __future__ import annotations

import cProfile
import gc
import importlib.metadata
import io
import os
import platform
import pstats
import subprocess
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CLK_TCK = os.sysconf("SC_CLK_TCK")
PAGE_KB = os.sysconf("SC_PAGE_SIZE") // 1024


def quantiles(values: Sequence[float]) -> dict[str, float]:
    """Median, p10, p90, p99, min and count of a sample (seconds in, as given)."""
    arr = np.asarray(values, dtype=np.float64)
    if arr.size == 0:
        raise ValueError("no values to summarise")
    p10, p50, p90, p99 = np.percentile(arr, [10, 50, 90, 99])
    return {"median": float(p50), "p10": float(p10), "p90": float(p90), "p99": float(p99),
            "min": float(arr.min()), "n": float(arr.size)}


def ratio(numerator: float, denominator: float) -> float:
    """numerator / denominator, inf when the denominator is zero (never NaN)."""
    if denominator == 0.0:
        return float("inf") if numerator else 1.0
    return numerator / denominator


def interleaved(
    runs: Mapping[str, Callable[[], float]], repeats: int
) -> dict[str, list[float]]:
    """Call each run ``repeats`` times, alternating between them, and collect what they return.

    Alternating A, B, A, B... means a contender and its peer see the same machine load;
    each call returns its own measurement (seconds per operation).
    """
    out: dict[str, list[float]] = {name: [] for name in runs}
    for _ in range(repeats):
        for name, run in runs.items():
            out[name].append(run())
    return out


def time_calls(fn: Callable[[], object], calls: int) -> float:
    """Wall seconds per call of ``fn`` over ``calls`` calls (garbage collector paused)."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        return (time.perf_counter() - t0) / calls
    finally:
        if enabled:
            gc.enable()


def profile(fn: Callable[[], object], runs: int, focus: str, top: int = 12) -> dict[str, Any]:
    """cProfile of ``runs`` calls of fn: where the time goes, per call.

    ``top_tottime``: the functions with the most own time (any module);
    ``top_cumtime``: the functions of modules whose path contains ``focus``, by
    inclusive time. Times are inflated by the profiler; shares are what to read.
    """
    prof = cProfile.Profile()
    prof.enable()
    for _ in range(runs):
        fn()
    prof.disable()
    raw: dict[Any, Any] = pstats.Stats(prof, stream=io.StringIO()).stats  # type: ignore[attr-defined]
    total = sum(v[2] for v in raw.values())
    rows = []
    for (fname, line, func), (_cc, ncalls, tottime, cumtime, _callers) in raw.items():
        if "/bench/" in fname:
            continue  # the harness's own lambdas and loops
        short = fname.split("/site-packages/")[-1].split("/src/")[-1]
        if short.startswith("/"):
            short = "/".join(short.split("/")[-2:])
        rows.append({"function": f"{short}:{line}({func})", "calls": ncalls / runs,
                     "tottime_ms": 1e3 * tottime / runs, "cumtime_ms": 1e3 * cumtime / runs,
                     "tottime_share": ratio(tottime, total)})
    own = [r for r in rows if focus in r["function"]]
    return {"runs": runs, "profiled_ms_per_call": 1e3 * total / runs,
            "top_tottime": sorted(rows, key=lambda r: -r["tottime_ms"])[:top],
            "top_cumtime": sorted(own, key=lambda r: -r["cumtime_ms"])[:top]}


# -- /proc ----------------------------------------------------------------------------
def cpu_seconds(pid: int) -> float:
    """utime + stime of a process (seconds), from /proc/<pid>/stat."""
    text = Path(f"/proc/{pid}/stat").read_text()
    fields = text[text.rindex(")") + 2 :].split()
    return (int(fields[11]) + int(fields[12])) / CLK_TCK


def rss_mb(pid: int | str = "self", peak: bool = False) -> float:
    """Resident set size (VmRSS, or its peak VmHWM) of a process in MB."""
    key = "VmHWM:" if peak else "VmRSS:"
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith(key):
            return int(line.split()[1]) / 1024.0
    raise ValueError(f"/proc/{pid}/status has no {key} line")


def loadavg() -> list[float]:
    """1, 5 and 15 minute load averages."""
    return [float(v) for v in Path("/proc/loadavg").read_text().split()[:3]]


# -- environment ------------------------------------------------------------------------
def _cpu_model() -> str:
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return platform.processor() or "unknown"


def _version(dist: str) -> str:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def _git(*args: str) -> str:
    try:
        out = subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True,
                             timeout=10, check=False)
    except (OSError, subprocess.TimeoutExpired):
        return "unknown"
    return out.stdout.strip() or "unknown"


def environment() -> dict[str, Any]:
    """What the numbers were measured on: CPU, cores, BLAS threading, versions, load."""
    import scipy.linalg  # noqa: F401 -- loads scipy's BLAS so threadpoolctl lists it
    import sklearn  # noqa: F401
    from threadpoolctl import threadpool_info

    blas = [
        {k: info.get(k) for k in ("internal_api", "num_threads", "version", "architecture",
                                   "threading_layer", "prefix")}
        for info in threadpool_info()
    ]
    return {
        "cpu_model": _cpu_model(),
        "logical_cpus": os.cpu_count(),
        "cpus_usable": len(os.sched_getaffinity(0)),
        "memory_gb": round(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE") / 2**30, 1),
        "kernel": platform.release(),
        "python": platform.python_version(),
        "versions": {d: _version(d) for d in
                     ("numpy", "scipy", "scikit-learn", "threadpoolctl", "rclpy")},
        "rmw_implementation": os.environ.get("RMW_IMPLEMENTATION", "default"),
        "openblas_num_threads": os.environ.get("OPENBLAS_NUM_THREADS", "unset"),
        "blas": blas,
        "git_commit": _git("rev-parse", "--short", "HEAD"),
        "git_dirty": bool(_git("status", "--porcelain", "--", "src", "bench") not in
                          ("", "unknown")),
        "loadavg_start": loadavg(),
    }
