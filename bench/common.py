"""Shared pieces of the benchmarks: timing, statistics, /proc readers, the environment record."""

from __future__ import annotations

import importlib.metadata
import os
import platform
import subprocess
import time
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
T = TypeVar("T")
R = TypeVar("R")


def quantiles(values: Iterable[Any], scale: float = 1.0) -> dict[str, float]:
    """Median, p10, p90, p99 and min of a sample (numbers or lists of them, pooled), times
    ``scale`` (1e3: seconds to ms)."""
    arr = scale * np.concatenate([np.ravel(np.asarray(v, dtype=np.float64)) for v in values])
    if arr.size == 0:
        raise ValueError("no values to summarise")
    p10, p50, p90, p99 = np.percentile(arr, [10, 50, 90, 99])
    return {"median": float(p50), "p10": float(p10), "p90": float(p90), "p99": float(p99),
            "min": float(arr.min())}


def ratio(numerator: float, denominator: float) -> float:
    """numerator / denominator, inf when the denominator is zero (never NaN)."""
    if denominator == 0.0:
        return float("inf") if numerator else 1.0
    return numerator / denominator


def timed(fn: Callable[[], R]) -> tuple[float, R]:
    """(wall seconds, result) of one call of ``fn``."""
    t0 = time.perf_counter()
    result = fn()
    return time.perf_counter() - t0, result


def timed_each(fn: Callable[[T], object], items: Iterable[T]) -> list[float]:
    """Wall seconds of each ``fn(item)`` in turn (nothing else in the timed region: µs count)."""
    out = []
    for item in items:
        t0 = time.perf_counter()
        fn(item)
        out.append(time.perf_counter() - t0)
    return out


def contest(runs: Mapping[str, Callable[[], T]], repeats: int, scale: float = 1.0,
            values: Callable[[T], Any] = lambda r: r
            ) -> tuple[dict[str, list[T]], dict[str, dict[str, float]]]:
    """Each run's results and the `quantiles` of their ``values(result)`` (a number or a list)
    pooled, times ``scale``: every run is called once untimed (warm-up), then ``repeats`` times
    alternating between them (A, B, A, B...) so a contender and its peer see the same load."""
    for run in runs.values():
        run()
    res: dict[str, list[T]] = {name: [] for name in runs}
    for _ in range(repeats):
        for name, run in runs.items():
            res[name].append(run())
    return res, {k: quantiles([values(r) for r in v], scale) for k, v in res.items()}


def cpu_seconds(pid: int | str) -> float:
    """utime + stime of a process ("self": this one) in seconds, from /proc/<pid>/stat."""
    text = Path(f"/proc/{pid}/stat").read_text()
    fields = text[text.rindex(")") + 2 :].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def rss_mb(pid: int | str = "self", peak: bool = False) -> float:
    """Resident set size (VmRSS, or its peak VmHWM) of a process in MB."""
    key = "VmHWM:" if peak else "VmRSS:"
    line = next(x for x in Path(f"/proc/{pid}/status").read_text().splitlines()
                if x.startswith(key))
    return int(line.split()[1]) / 1024.0


def git_commit() -> str:
    """Short commit of the checkout, and whether src/ or bench/ differ from it."""
    def git(*args: str) -> str:
        try:
            return subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True,
                                  text=True, timeout=10, check=False).stdout.strip()
        except (OSError, subprocess.TimeoutExpired):
            return "unknown"
    dirty = git("status", "--porcelain", "--", "src", "bench")
    return (git("rev-parse", "--short", "HEAD") or "unknown (not a git checkout)") + (
        " with uncommitted changes" if dirty else "")


def _version(dist: str) -> str:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def environment() -> dict[str, Any]:
    """What the numbers were measured on: CPU, cores, BLAS threading, versions."""
    import scipy.linalg  # noqa: F401 -- loads scipy's BLAS so threadpoolctl lists it
    import sklearn  # noqa: F401
    from threadpoolctl import threadpool_info

    cpuinfo = Path("/proc/cpuinfo").read_text().splitlines()
    return {
        "cpu_model": next((line.split(":", 1)[1].strip() for line in cpuinfo
                           if line.startswith("model name")), platform.processor()),
        "logical_cpus": os.cpu_count(), "cpus_usable": len(os.sched_getaffinity(0)),
        "memory_gb": round(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE") / 2**30, 1),
        "kernel": platform.release(), "python": platform.python_version(),
        "versions": {d.replace("-", "_"): _version(d) for d in
                     ("numpy", "scipy", "scikit-learn", "threadpoolctl", "rclpy")},
        "rmw_implementation": os.environ.get("RMW_IMPLEMENTATION", "default"),
        "openblas_num_threads": os.environ.get("OPENBLAS_NUM_THREADS", "unset"),
        "blas": "; ".join(f"{b.get('internal_api')} {b.get('version')} ({b.get('prefix')}, "
                          f"{b.get('num_threads')} thread(s), {b.get('architecture')})"
                          for b in threadpool_info()),
    }
