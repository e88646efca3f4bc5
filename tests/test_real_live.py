"""real-live on a few real trials: the recordings, replayed through fresh feature and learner
node processes, give the offline descriptors, the offline curves, and a service repetition
equal to the library's."""

from __future__ import annotations

import json

import pytest
from texture_features.dataset import default_dataset_path

from experiments.protocol import Protocol

DATASET = default_dataset_path()
needs_dataset = pytest.mark.skipif(
    DATASET is None, reason="real dataset biotac_slide_20_50 not found (set BIOTAC_SLIDE_20_50)")


@pytest.mark.ros
@needs_dataset
def test_real_trials_through_the_live_nodes_equal_the_library(tmp_path):
    from experiments.real_live import LiveOptions, run, write

    result = run(tmp_path, seed=0, reps=2, protocol=Protocol(2, 1, 2, 1),
                 options=LiveOptions(rate=2.0, materials=(1, 2, 3, 4), trials=(1, 2, 3)),
                 progress=False)
    js, png = write(result, tmp_path)
    saved = json.loads(js.read_text())
    assert png.is_file() and png.stat().st_size > 0
    assert (saved["trials_complete"], saved["trials_total"]) == (12, 12), saved["trials_missing"]
    assert saved["descriptor_max_abs_diff"] <= 1e-9
    for key in ("hybrid", "no_transfer"):
        assert saved[key]["mean"] == saved[f"offline_{key}"]["mean"]
        assert len(saved[key]["mean"]) == 2
    services = saved["service_repetition"]
    assert services["max_score_diff_vs_facade"] <= 1e-9
    assert services["hybrid_equals_library"] and services["no_transfer_equals_library"]
    assert saved["service_repetition_matches_library"] is True
    assert all(goal["met"] for goal in saved["goals"])
    # Nothing of the run is left but its two files: the converted bag was its own, removed.
    assert sorted(p.name for p in tmp_path.iterdir()) == ["real-live.json", "real-live.png"]


def test_a_bad_rate_is_refused_before_anything_runs(tmp_path, capsys):
    from experiments.real_live import main

    assert main(["--out", str(tmp_path / "out"), "--rate", "0"]) == 2
    assert "rate must be in (0, 100]" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_a_bad_selection_is_a_usage_error(tmp_path, capsys):
    from experiments.real_live import main

    with pytest.raises(SystemExit) as exc:
        main(["--out", str(tmp_path / "out"), "--materials", "3-1"])
    assert exc.value.code == 2
    assert "a range rising" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


@needs_dataset
@pytest.mark.parametrize(("argv", "message"), [
    (["--materials", "1-3"], "at least 4 materials"),
    (["--materials", "1-4", "--trials", "1-5"], "50 trials per material"),
])
def test_a_selection_too_small_for_the_protocol_is_refused_before_replaying(
        tmp_path, capsys, argv, message):
    from experiments.real_live import main

    assert main(["--out", str(tmp_path / "out"), *argv]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
