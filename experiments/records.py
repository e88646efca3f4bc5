"""Flat records and the one renderer that turns them into markdown tables.

Shared by `make bench` (docs/performance.md) and ``python -m experiments.report``
(docs/results.md); it imports nothing of either, so both may use it.

A benchmark section returns its figures as `Record`s: what was measured, its goal (text
made from the constant the measuring code checks), the peer or floor beside it, their
ratio and the verdict, decided where the figure is measured (None: no goal). Other tables
are lists of flat rows (column name -> value); `table` formats the cells.
"""

# ruff: noqa: RUF001 -- the documents are typeset (multiplication sign, dashes)

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

SUMMARY_HEADERS: dict[str, str] = {
    "figure": "Figure", "goal": "Goal", "measured": "Measured",
    "peer": "Peer / floor (same run)", "ratio": "Ratio", "met": "Verdict"}


@dataclass(frozen=True)
class Record:
    """One figure of the summary; ``met`` is None when the figure has no goal."""

    figure: str
    goal: str
    measured: str
    peer: str
    ratio: str
    met: bool | None = None

    def row(self) -> dict[str, Any]:
        """The record as a flat JSON row."""
        return asdict(self)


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
    if "e" in text and abs(v) >= 1:
        text = f"{v:.{max(0, digits - 1)}f}"
    return text


def pct(x: Any) -> str:
    """A fraction as a percentage (one decimal)."""
    return "–" if x is None or isinstance(x, str) else f"{100 * float(x):.1f} %"


def verdict(met: bool | None) -> str:
    """The goal's verdict cell."""
    return "–" if met is None else "**met**" if met else "**missed**"


def table(rows: Sequence[Mapping[str, Any]], headers: Sequence[str] | None = None) -> str:
    """A markdown table of flat rows; columns are the first row's keys unless given.

    Strings are printed as they are, numbers with `num`, booleans as yes/no.
    """
    if not rows:
        return "*No rows.*"
    keys = list(headers) if headers is not None else list(rows[0])
    out = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    out += ["| " + " | ".join(num(r.get(k)) for k in keys) + " |" for r in rows]
    return "\n".join(out)


def summary_table(records: Sequence[Mapping[str, Any]]) -> str:
    """The summary: one row per record, the verdict in bold."""
    rows = [{SUMMARY_HEADERS[k]: verdict(r[k]) if k == "met" else r[k] for k in SUMMARY_HEADERS}
            for r in records]
    return table(rows, list(SUMMARY_HEADERS.values()))


def summary_lines(records: Sequence[Mapping[str, Any]]) -> str:
    """The summary as plain lines for a terminal."""
    return "\n".join(f"  {r['figure']}: {r['measured']} | {r['peer']} | {r['ratio']} "
                     f"{verdict(r['met'])}".replace("**", "") for r in records)
