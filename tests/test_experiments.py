"""The experiment runs at a tiny size: JSON schema, finite curves in [0, 1], determinism.

The protocol is shrunk (4/2 trials per prior texture, 3/2 per new texture, 2
repetitions) so all seven runs take seconds; the real-data runs skip without the
dataset.
"""

from __future__ import annotations

import io
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from transfer_learner.settings import LearnerConfig

from experiments import open_set
from experiments.datasets import DescriptorSet, real_set, simulated_descriptors, simulated_set
from experiments.errors import ProtocolError, UnknownExperimentError
from experiments.progress import ProgressBar
from experiments.protocol import Protocol, draw_split
from experiments.run import run_experiments
from experiments.suite import EXPERIMENTS, FIG4_OBJECTS

ROOT = Path(__file__).resolve().parents[1]
TINY = Protocol(n_prior_train=4, n_prior_test=2, n_new_train=3, n_new_test=2)
SIM_RUNS = ["fig4", "fig3a", "fig3b", "fig3c"]
REAL_RUNS = ["real", "real-5priors", "real-negative"]


def _real_available() -> bool:
    from texture_features.dataset import default_dataset_path

    return default_dataset_path() is not None


needs_real = pytest.mark.skipif(not _real_available(),
                                reason="real dataset biotac_slide_20_50.npz not found")


@pytest.fixture(scope="module")
def sim_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("sim_results")
    results = run_experiments(SIM_RUNS, out, seed=0, reps=2, protocol=TINY, cache=False,
                              progress=False)
    return out, {r["name"]: r for r in results}


@pytest.fixture(scope="module")
def real_out(tmp_path_factory):
    if not _real_available():
        pytest.skip("real dataset biotac_slide_20_50.npz not found")
    out = tmp_path_factory.mktemp("real_results")
    results = run_experiments(REAL_RUNS, out, seed=0, reps=2, protocol=TINY, cache=False,
                              progress=False)
    return out, {r["name"]: r for r in results}


def _check_curve(block, n_t):
    assert set(block) >= {"mean", "std"}
    for key in ("mean", "std"):
        values = np.asarray(block[key], dtype=float)
        assert values.shape == (n_t,)
        assert np.all(np.isfinite(values))
        assert np.all(values >= 0.0)
        assert np.all(values <= 1.0)


def _check_curve_result(result, out, name):
    on_disk = json.loads((out / f"{name}.json").read_text())
    assert on_disk == json.loads(json.dumps(result))
    assert on_disk["name"] == name
    assert isinstance(on_disk["protocol"], dict)
    assert on_disk["t"] == [1, 2, 3]
    _check_curve(on_disk["hybrid"], 3)
    _check_curve(on_disk["no_transfer"], 3)
    assert 0.0 <= on_disk["prior_accuracy"] <= 1.0
    assert on_disk["seconds"] > 0.0
    assert on_disk["variants"], "every curve run reports variants"
    for block in on_disk["variants"].values():
        _check_curve(block, 3)
    assert on_disk["protocol"]["reps"] == 2
    # The default learns a metric from the priors; the plain-metric learners sit beside it.
    assert on_disk["protocol"]["learner_defaults"]["metric"] == "within_class"
    assert {"hybrid_standard_metric", "no_transfer_standard_metric"} <= set(on_disk["variants"])
    gain = np.asarray(on_disk["hybrid_minus_hybrid_standard_metric"]["mean"], dtype=float)
    assert gain.shape == (3,) and np.all(np.abs(gain) <= 1.0)
    assert (out / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("name", ["fig3a", "fig3b", "fig3c"])
def test_simulator_curve_runs_write_the_schema(sim_out, name):
    out, results = sim_out
    _check_curve_result(results[name], out, name)


@needs_real
@pytest.mark.parametrize("name", REAL_RUNS)
def test_real_curve_runs_write_the_schema(real_out, name):
    out, results = real_out
    _check_curve_result(results[name], out, name)


def test_fig4_writes_confusion_and_dissimilar_set(sim_out):
    out, _ = sim_out
    result = json.loads((out / "fig4.json").read_text())
    labels = result["labels"]
    assert labels == list(FIG4_OBJECTS)
    conf = np.asarray(result["confusion"])
    assert conf.shape == (20, 20)
    assert conf.dtype.kind == "i"
    # Every held-out trial is counted once: rows sum to the test trials per object.
    assert np.all(conf.sum(axis=1) == TINY.n_new_test)
    assert np.asarray(result["confusion_total"]).sum() == 2 * 20 * TINY.n_new_test
    assert len(result["dissimilar"]) >= 2
    assert set(result["dissimilar"]) <= set(result["new"])
    assert (out / "fig4.png").read_bytes()[:4] == b"\x89PNG"


def test_fig3c_uses_the_dissimilar_set_of_fig4(sim_out):
    out, results = sim_out
    fig4 = json.loads((out / "fig4.json").read_text())
    proto = results["fig3c"]["protocol"]
    assert proto["new_objects"] == fig4["dissimilar"]
    assert proto["dissimilar_source"] == str(out / "fig4.json")
    assert results["fig3c"]["protocol"]["n_new"] == len(fig4["dissimilar"])


def test_plain_metric_references_are_the_plain_metric_learners(tmp_path, sim_out):
    """The *_standard_metric rows equal a run whose learner uses the plain metric."""
    from transfer_learner.learner import LearnerConfig

    from experiments.suite import RunContext, run_named

    _, results = sim_out
    ctx = RunContext(tmp_path, 0, TINY, None, progress=False,
                     learner=LearnerConfig(metric="standard"))
    plain = run_named("fig3b", ctx, reps=2, variant_names=())
    ref = results["fig3b"]["variants"]
    assert plain["hybrid"] == ref["hybrid_standard_metric"]
    assert plain["no_transfer"] == ref["no_transfer_standard_metric"]
    assert "hybrid_standard_metric" not in plain["variants"]


def test_fig3b_uses_five_of_the_ten_priors(sim_out):
    _, results = sim_out
    drawn = results["fig3b"]["textures"][0]
    assert len(drawn["priors"]) == 5
    assert set(drawn["priors"]) <= set(results["fig3a"]["protocol"]["prior_pool"])


@needs_real
def test_noise_priors_are_near_chance_and_real_priors_are_not(real_out):
    _, results = real_out
    assert results["real"]["prior_accuracy"] > results["real-negative"]["prior_accuracy"] + 0.3
    assert results["real-negative"]["protocol"]["shuffled_prior_labels"] is True
    assert "no_transfer_true_kernel" in results["real-negative"]["variants"]
    assert len(results["real-5priors"]["textures"][0]["priors"]) == 5


def test_runs_are_deterministic_in_the_seed(tmp_path):
    a = run_experiments(["fig3b"], tmp_path / "a", seed=3, reps=1, protocol=TINY, cache=False,
                        progress=False)[0]
    b = run_experiments(["fig3b"], tmp_path / "b", seed=3, reps=1, protocol=TINY, cache=False,
                        progress=False)[0]
    c = run_experiments(["fig3b"], tmp_path / "c", seed=4, reps=1, protocol=TINY, cache=False,
                        progress=False)[0]
    for key in ("hybrid", "no_transfer", "variants", "textures", "prior_hyperparameters"):
        assert a[key] == b[key]
    assert (a["textures"], a["hybrid"], a["prior_hyperparameters"]) != (
        c["textures"], c["hybrid"], c["prior_hyperparameters"])


def test_unknown_experiment_is_refused(tmp_path):
    with pytest.raises(UnknownExperimentError, match="fig9"):
        run_experiments(["fig9"], tmp_path, protocol=TINY, progress=False)
    assert "fig9" not in EXPERIMENTS


def test_cli_runs_one_experiment_and_rejects_bad_arguments(tmp_path):
    cmd = [sys.executable, "-m", "experiments.run", "fig4", "--out", str(tmp_path),
           "--reps", "1", "--trials", "4,2,3,2", "--no-cache"]
    done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "fig4" in done.stderr  # the progress bar and the summary line
    assert json.loads((tmp_path / "fig4.json").read_text())["protocol"]["reps"] == 1
    bad = subprocess.run([*cmd[:4], "--trials", "4,2"], cwd=ROOT, capture_output=True,
                         text=True, timeout=60)
    assert bad.returncode == 2
    assert "--trials" in bad.stderr


def test_split_is_disjoint_and_presents_every_new_texture_once_per_round():
    X, labels, names = simulated_descriptors(["red ball", "apple", "spray", "soap"], 6, seed=1)
    data = DescriptorSet(X, tuple(labels), names, "test")
    split = draw_split(data, ["red ball", "apple"], ["spray", "soap"], TINY,
                       np.random.default_rng(0))
    assert len(set(split.prior_train) | set(split.prior_test)) == 2 * TINY.per_prior
    train_rows = [row for rnd in split.rounds for row, _ in rnd]
    assert len(set(train_rows)) == len(train_rows) == 2 * TINY.n_new_train
    assert not set(train_rows) & set(split.new_test.tolist())
    for rnd in split.rounds:
        assert sorted(lab for _, lab in rnd) == ["soap", "spray"]
    for row, lab in split.rounds[0]:
        assert labels[row] == lab
    with pytest.raises(ProtocolError, match="spray"):
        draw_split(data, ["red ball", "apple"], ["spray", "soap"], Protocol(4, 2, 5, 2),
                   np.random.default_rng(0))


def test_simulated_set_matches_the_reference_generator():
    X, labels, _ = simulated_descriptors(["orange", "spray"], 2, seed=5)
    data = simulated_set(["spray", "orange"], 2, seed=5)
    assert data.labels == (*labels[2:], *labels[:2]) == ("spray", "spray", "orange", "orange")
    np.testing.assert_array_equal(data.X[2:], X[:2])
    np.testing.assert_array_equal(data.X[:2], X[2:])


@needs_real
def test_real_descriptor_cache_round_trips(tmp_path):
    first = real_set(max_per_label=2, cache_dir=tmp_path)
    files = list(tmp_path.glob("real_*.npz"))
    assert len(files) == 1
    assert first.X.shape == (40, len(first.names))
    with np.load(files[0], allow_pickle=False) as cached:
        np.testing.assert_array_equal(cached["X"], first.X)
        assert tuple(cached["labels"]) == first.labels


def test_progress_bar_prints_tenths_without_a_terminal():
    stream = io.StringIO()
    with ProgressBar("demo", 20, stream=stream) as bar:
        for _ in range(20):
            bar.advance()
    lines = stream.getvalue().splitlines()
    assert len(lines) == 10
    assert lines[-1].count("#") == 30
    assert "20/20" in lines[-1]
    quiet = io.StringIO()
    with ProgressBar("demo", 3, stream=quiet, enabled=False) as bar:
        bar.advance(3)
    assert quiet.getvalue() == ""
    with pytest.raises(ValueError, match="total"):
        ProgressBar("demo", 0)


def test_goals_are_reported_as_numbers(sim_out):
    _, results = sim_out
    for name in ("fig3a", "fig3c"):
        goals = results[name]["goals"]
        assert goals
        for g in goals:
            assert isinstance(g["met"], bool)
            assert math.isfinite(g["value"])


def _check_open_set(result, out, name, n_t):
    on_disk = json.loads((out / f"{name}.json").read_text())
    assert on_disk == json.loads(json.dumps(result))
    assert (out / f"{name}.png").is_file()
    assert on_disk["t"] == list(range(1, n_t + 1))
    for key in ("auroc", "detect_at_5"):
        values = np.asarray(on_disk[key]["mean"], dtype=float)
        assert values.shape == (n_t,) and np.all((values >= 0.0) & (values <= 1.0))
    assert on_disk["default_threshold"] == LearnerConfig().unknown_threshold
    assert on_disk["score"] in on_disk["scores"]
    assert set(on_disk["at_default_threshold"]) == {
        "false_unknown", "detected", "seen_accuracy_unknown_on", "seen_accuracy_closed_set"}
    for drawn in on_disk["textures"]:
        assert not set(drawn["seen"]) & set(drawn["unseen"]) and drawn["unseen"]
    return on_disk


def test_sim_open_set_writes_auroc_detection_and_the_threshold(tmp_path):
    result = open_set.run("sim-open-set", tmp_path, seed=0, reps=2, protocol=TINY,
                          cache=False, progress=False)
    on_disk = _check_open_set(result, tmp_path, "sim-open-set", 3)
    assert on_disk["protocol"]["n_seen"] == 8 and on_disk["protocol"]["n_unseen"] == 4


@needs_real
def test_real_open_set_uses_the_real_runs_textures(tmp_path, real_out):
    result = open_set.run("real-open-set", tmp_path, seed=0, reps=2, protocol=TINY,
                          cache=False, progress=False)
    _check_open_set(result, tmp_path, "real-open-set", 3)
    real = real_out[1]["real"]["textures"]
    for drawn, same in zip(result["textures"], real, strict=True):
        assert drawn["priors"] == same["priors"]
        assert sorted(drawn["seen"] + drawn["unseen"]) == sorted(same["new"])
        assert len(drawn["seen"]) == 7


def test_cli_runs_an_open_set_experiment(tmp_path):
    cmd = [sys.executable, "-m", "experiments.run", "sim-open-set", "--out", str(tmp_path),
           "--reps", "1", "--trials", "4,2,3,2", "--no-cache", "--quiet"]
    done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    result = json.loads((tmp_path / "sim-open-set.json").read_text())
    assert len(result["auroc"]["mean"]) == len(result["detect_at_5"]["mean"]) == 3
