"""The benchmark report: records rendered in one place, partial runs merged, not lost."""

# ruff: noqa: RUF001 -- the report is typeset (multiplication sign, dashes)

from __future__ import annotations

from collections import defaultdict
from typing import Any

from bench import run_all
from bench.run_all import merge
from experiments.records import Record, summary_table, table

SECTIONS = ("simulator_core", "load")


def _section(command: str, figure: str, met: bool | None) -> dict[str, Any]:
    return {"run": {"started_utc": "2026-01-01T00:00:00+00:00", "command": command,
                    "commit": "abc1234", "seconds": 1.0, "quick": False,
                    "loadavg_start": [1.0, 1.0, 1.0], "loadavg_end": [1.0, 1.0, 1.0]},
            "records": [Record(figure, "≥ 50× real time", "397×", "real time (1×)", "397×",
                               met).row()],
            "table": [{"What": "generate_trial", "Cost": 7.564}], "trial_s": 3.0,
            "busy": {"cpu_share": {"learner": 0.015}}}


def test_a_partial_run_replaces_only_its_sections_and_each_keeps_its_run() -> None:
    first = merge({}, {"simulator_core": _section("python -m bench.run_all", "core", True),
                       "load": _section("python -m bench.run_all", "old load", False)}, {})
    second = merge(first, {"load": _section("python -m bench.run_all --only load",
                                            "new load", None)}, {"cpu_model": "x"})
    assert second["simulator_core"] == first["simulator_core"]
    assert second["load"]["records"][0]["figure"] == "new load"
    runs = run_all.runs(second, SECTIONS)
    assert "`python -m bench.run_all` |" in runs and "`python -m bench.run_all --only load`" in runs


def test_records_become_the_summary_with_the_verdict_decided_by_the_section() -> None:
    rows = [_section("c", "met one", True)["records"][0],
            _section("c", "missed one", False)["records"][0],
            _section("c", "no goal", None)["records"][0]]
    text = summary_table(rows)
    assert text.splitlines()[0] == ("| Figure | Goal | Measured | Peer / floor (same run) | "
                                    "Ratio | Verdict |")
    assert "| met one |" in text and text.count("**met**") == 1
    assert text.count("**missed**") == 1 and text.splitlines()[-1].endswith("| – |")


def test_template_fields_name_values_by_their_path() -> None:
    fields: defaultdict[str, str] = defaultdict(lambda: "–")
    run_all._flatten("", {"simulator_core": _section("c", "f", True)}, fields)
    assert fields["simulator_core_trial_s"] == "3"
    assert fields["simulator_core_busy_cpu_share_learner"] == "1.5 %"
    assert fields["simulator_core_table"] == table([{"What": "generate_trial", "Cost": "7.56"}])
    assert fields["not_measured"] == "–"


def test_every_template_field_is_a_value_of_the_last_results() -> None:
    """After `make bench`: the template names only values the results hold (results/ is not
    in git, so a fresh clone has none to check)."""
    import json
    from string import Template

    import pytest

    path = run_all.ROOT / "results" / "bench.json"
    if not path.is_file():
        pytest.skip("no results/bench.json: run `make bench` first")
    results = json.loads(path.read_text())
    fields: dict[str, str] = {}
    run_all._flatten("", results, fields)
    names = {m.group("named") or m.group("braced")
             for m in Template.pattern.finditer(run_all.TEMPLATE.read_text())} - {None}
    assert names - {"summary", "runs"} <= set(fields), sorted(names - set(fields))
