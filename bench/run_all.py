"""`make bench`: run every benchmark, write results/bench.json and docs/performance.md.

Usage: ``python -m bench.run_all [--quick] [--only SECTION ...]``. ``--quick`` cuts
repetitions (to check the harness, not for numbers); ``--only`` runs some sections and keeps
the others from the previous results/bench.json (each section records the run it comes
from). A section that fails is recorded with its error, the rest still run, exit status 1.

The document is bench/performance_template.md, plain `string.Template` text: ``$summary``
is every section's records as one table, ``$runs`` the run each section comes from; every
other field names a value of the results by its path joined by ``_``
(``$transfer_step_core_ms_median``): a number with 3 significant digits (a percentage when
its path says share, fraction or accuracy), a list of flat rows as a table, "–" if absent.
"""

# ruff: noqa: RUF001, RUF002 -- the document is typeset (dashes)

from __future__ import annotations

import argparse
import functools
import json
import os
import sys
import time
import traceback
from collections import defaultdict
from collections.abc import Callable, Sequence
from datetime import UTC, datetime
from string import Template
from typing import Any

from tactile_common.atomic_io import atomic_write

from bench.common import ROOT, environment, git_commit
from experiments.records import num, pct, summary_lines, summary_table, table

RESULTS = ROOT / "results" / "bench.json"
REPORT = ROOT / "docs" / "performance.md"
TEMPLATE = ROOT / "bench" / "performance_template.md"
PERCENT_KEYS = ("share", "fraction", "accuracy")
SECTIONS: tuple[str, ...] = ("simulator_core", "features_core", "online_update",
                             "transfer_step", "task_growth", "prior_training", "prior_scale",
                             "ros", "load")


def _json_safe(value: Any) -> Any:
    """Plain JSON: numpy scalars become numbers, the floats JSON cannot hold (inf, NaN) strings."""
    return json.loads(json.dumps(value, default=lambda o: o.item()), parse_constant=str)


def run(sections: Sequence[str], quick: bool, command: str) -> dict[str, Any]:
    """Run the chosen sections in order; each result carries its run (errors recorded).

    The learner and ROS sections share one prepared data set, made when the first needs it.
    """
    from bench import cores, learning, online, ros_bench

    results: dict[str, Any] = {}

    def n(quick_value: Any, full_value: Any) -> Any:
        return quick_value if quick else full_value

    @functools.cache
    def prepared() -> learning.Prepared:
        results["data"] = learning.describe(p := learning.prepare())
        return p

    jobs: dict[str, Callable[[], dict[str, Any]]] = {
        "simulator_core": lambda: cores.simulator(n(2, 5), n(1000, 5000)),
        "features_core": lambda: cores.descriptor(n(50, 300)),
        "online_update": lambda: online.online_updates(prepared(), n(3, 15)),
        "transfer_step": lambda: learning.transfer_step(prepared(), n(5, 30)),
        "task_growth": lambda: online.task_growth(prepared(), n(3, 5),
                                                   n((100, 300), (100, 300, 1000))),
        "prior_training": lambda: learning.prior_training(prepared(), n(2, 7)),
        "prior_scale": lambda: learning.prior_scale(prepared(), n(3, 7), n(2, 5)),
        "ros": lambda: ros_bench.run(prepared(), quick),
        "load": lambda: ros_bench.load(quick)}
    for name in sections:
        started, load0, t0 = datetime.now(UTC), os.getloadavg(), time.monotonic()
        print(f"bench: {name} ...", flush=True)
        try:
            results[name] = jobs[name]()
        except Exception as exc:  # a failed section is reported, the others still run
            results[name] = {"error": f"{type(exc).__name__}: {exc}"}
            traceback.print_exc()
        results[name]["run"] = {"started_utc": started.isoformat(timespec="seconds"),
                                "seconds": time.monotonic() - t0, "command": command,
                                "commit": git_commit(), "quick": quick,
                                "loadavg_start": [round(x, 2) for x in load0],
                                "loadavg_end": [round(x, 2) for x in os.getloadavg()]}
        print(f"bench: {name} done in {time.monotonic() - t0:.1f} s", flush=True)
    return results


def merge(previous: dict[str, Any], fresh: dict[str, Any], env: dict[str, Any]
          ) -> dict[str, Any]:
    """The previous results with the sections just run replaced (each keeps its own run)."""
    return dict(_json_safe({**previous, **fresh, "environment": env}))


def _flatten(prefix: str, value: Any, out: dict[str, str]) -> None:
    if isinstance(value, dict):
        for key, v in value.items():
            _flatten(f"{prefix}_{key}" if prefix else str(key), v, out)
    elif isinstance(value, list) and value and isinstance(value[0], dict):
        if all(not isinstance(c, dict | list) for row in value for c in row.values()):
            out[prefix] = table(value)  # flat rows only: raw measurements are not tables
    elif isinstance(value, list):
        out[prefix] = ", ".join(num(v) for v in value)
    elif isinstance(value, float) and any(k in prefix for k in PERCENT_KEYS):
        out[prefix] = pct(value)
    else:
        out[prefix] = num(value)


def records(results: dict[str, Any], sections: tuple[str, ...]) -> list[dict[str, Any]]:
    """Every section's records, in section order."""
    return [r for s in sections for r in results.get(s, {}).get("records", [])]


def runs(results: dict[str, Any], sections: tuple[str, ...]) -> str:
    """Which run each section comes from (a partial run replaces only its sections)."""
    rows = []
    for s in sections:
        r = results.get(s, {}).get("run", {})
        rows.append({"section": s, "started (UTC)": r.get("started_utc", "not run"),
                     "command": f"`{r['command']}`" if r else "–", "commit": r.get("commit"),
                     "seconds": r.get("seconds"), "load average at start, end":
                     f"{r['loadavg_start']}, {r['loadavg_end']}" if r else "–", "result":
                     results[s].get("error", "quick (harness check)" if r["quick"] else "ok")
                     if r else "–"})
    return table(rows)


def render(results: dict[str, Any], sections: tuple[str, ...]) -> str:
    """The whole document ("–" where the results hold no value the template names)."""
    fields: defaultdict[str, str] = defaultdict(lambda: "–", runs=runs(results, sections),
                                                summary=summary_table(records(results, sections)))
    _flatten("", {k: v for k, v in results.items() if k not in fields}, fields)
    return Template(TEMPLATE.read_text()).substitute(fields)


def main(argv: Sequence[str] | None = None) -> int:
    """Run, merge into results/bench.json (other sections kept), write docs/performance.md."""
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="few repetitions (harness check)")
    parser.add_argument("--only", nargs="+", choices=SECTIONS, help="sections to run")
    args = parser.parse_args(argv)
    sections = tuple(args.only) if args.only else SECTIONS
    command = " ".join(["python -m bench.run_all", *(sys.argv[1:] if argv is None else argv)])
    merged = merge(json.loads(RESULTS.read_text()) if RESULTS.is_file() else {},
                   run(sections, args.quick, command), environment())
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(RESULTS, (json.dumps(merged, indent=1) + "\n").encode())
    atomic_write(REPORT, render(merged, SECTIONS).encode())
    print(f"bench: wrote {RESULTS.relative_to(ROOT)} and {REPORT.relative_to(ROOT)}")
    print(summary_lines(records(merged, SECTIONS)))
    return 1 if any("error" in merged[s] for s in sections) else 0


if __name__ == "__main__":
    raise SystemExit(main())
