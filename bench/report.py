"""docs/performance.md from results/bench.json: bench/performance_template.md with its fields.

The template is plain `string.Template` text. ``$summary`` is every section's records as
one table, ``$runs`` the run each section comes from; every other field names a value of
the results by its path, joined by ``_`` (``$transfer_step_core_ms_median``): a number is
printed with 3 significant digits (as a percentage when its path says share, fraction or
accuracy), a list of flat rows as a table. A field the results do not hold prints as "–".
"""

# ruff: noqa: RUF001, RUF002 -- the document is typeset (dashes)

from __future__ import annotations

from string import Template
from typing import Any

from bench.common import ROOT
from experiments.records import num, pct, summary_table, table

TEMPLATE = ROOT / "bench" / "performance_template.md"
PERCENT_KEYS = ("share", "fraction", "accuracy")


class _Fields(dict[str, str]):
    def __missing__(self, key: str) -> str:
        return "–"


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
        run = results.get(s, {}).get("run", {})
        rows.append({"section": s, "started (UTC)": run.get("started_utc", "not run"),
                     "command": f"`{run['command']}`" if "command" in run else "–",
                     "commit": run.get("commit"), "seconds": run.get("seconds"),
                     "load average at start, end": f"{run.get('loadavg_start')}, "
                     f"{run.get('loadavg_end')}" if run else "–",
                     "result": results[s].get("error", "quick (harness check)"
                                              if run.get("quick") else "ok") if run else "–"})
    return table(rows)


def render(results: dict[str, Any], sections: tuple[str, ...]) -> str:
    """The whole document."""
    fields = _Fields(summary=summary_table(records(results, sections)),
                     runs=runs(results, sections))
    _flatten("", {k: v for k, v in results.items() if k not in fields}, fields)
    return Template(TEMPLATE.read_text()).substitute(fields)
