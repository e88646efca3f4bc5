"""The model store round-trips the exact state, refuses every damaged file by name, and
reads the earlier format 2 while refusing format 1."""

import hashlib
import io
import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest
from transfer_learner.errors import ModelFileError
from transfer_learner.learner import TransferLearner
from transfer_learner.multikt import MultiKTConfig
from transfer_learner.online import HybridConfig
from transfer_learner.store import (
    FORMAT_VERSION,
    MANIFEST,
    load_state,
    read_state,
    save_learner,
)

FORMAT2 = Path(__file__).parent / "data" / "format2"
"""Stores written by the library before its settings and persistence were reorganised."""


def load_learner(directory):
    """A fresh learner holding the state saved in directory."""
    learner = TransferLearner()
    learner.adopt(load_state(directory))
    return learner


def _state_file(directory):
    manifest = json.loads((directory / MANIFEST).read_text())
    return directory / manifest["state_file"], manifest


@pytest.mark.parametrize(
    "hybrid", [HybridConfig(), HybridConfig(C=30.0, multikt=MultiKTConfig(
        radius=1.0, class_balance=False, top_k=2, min_prior_auc=None, min_prior_z=None))],
    ids=["default", "top2-noguard"],
)
@pytest.mark.parametrize("metric", ["standard", "within_class"])
def test_round_trip_gives_identical_predictions_and_continues_identically(tmp_path, hybrid,
                                                                          metric, small_learner):
    for method in ("hybrid", "no_transfer"):
        learner, probe = small_learner(method, hybrid=hybrid, metric=metric)
        path = save_learner(learner, tmp_path / method)
        assert path.name == MANIFEST
        loaded = load_learner(tmp_path / method)
        assert loaded.status() == learner.status()
        for x in probe:
            assert loaded.classify(x) == learner.classify(x)
        for x in probe[:5]:
            a = learner.add_sample(x, "late")
            b = loaded.add_sample(x, "late")
            assert a == b
        assert loaded.classify(probe[0]) == learner.classify(probe[0])


def test_every_phase_round_trips(tmp_path, small_learner):
    empty = TransferLearner()
    save_learner(empty, tmp_path / "empty")
    assert load_learner(tmp_path / "empty").status() == empty.status()
    collecting = TransferLearner()
    collecting.add_prior_samples(np.eye(3), ["a", "b", "a"])
    save_learner(collecting, tmp_path / "collecting")
    again = load_learner(tmp_path / "collecting")
    assert again.status() == collecting.status()
    learner, _ = small_learner()
    learner.train_priors()
    save_learner(learner, tmp_path / "priors")
    assert load_learner(tmp_path / "priors").phase == "priors_trained"


def test_saving_again_replaces_atomically_and_cleans_up(tmp_path, small_learner):
    learner, probe = small_learner()
    save_learner(learner, tmp_path)
    first, _ = _state_file(tmp_path)
    learner.add_sample(probe[0], "another")
    save_learner(learner, tmp_path)
    second, manifest = _state_file(tmp_path)
    assert first != second
    assert not first.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([MANIFEST, second.name])
    assert manifest["model_version"] == learner.model_version
    assert manifest["format_version"] == FORMAT_VERSION


def test_load_into_a_live_learner_swaps_only_on_success(tmp_path, small_learner):
    learner, probe = small_learner()
    save_learner(learner, tmp_path / "good")
    other, _ = small_learner(seed=3, n_task=3)
    before = other.status()
    (tmp_path / "bad").mkdir()
    with pytest.raises(ModelFileError, match="not found"):
        other.load(tmp_path / "bad")
    assert other.status() == before
    version = other.model_version
    other.load(tmp_path / "good")
    assert other.classify(probe[0]) == learner.classify(probe[0])
    assert other.model_version > version  # monotonic within a process
    fresh = TransferLearner()
    fresh.load(tmp_path / "good")
    assert fresh.model_version == learner.model_version  # a restart resumes the version


DAMAGES = {}
"""Ways to damage a saved store, by name: (damage(directory), what the refusal must say)."""


def refused_with(message):
    """Register a damage and the phrase the load's refusal must contain."""
    def register(damage):
        DAMAGES[damage.__name__] = (damage, message)
        return damage
    return register


@refused_with("bytes")
def truncated(d):
    f, _ = _state_file(d)
    data = f.read_bytes()
    f.write_bytes(data[: len(data) // 2])


@refused_with("SHA-256")
def flipped_byte(d):
    f, _ = _state_file(d)
    data = bytearray(f.read_bytes())
    data[len(data) // 3] ^= 0x40
    f.write_bytes(bytes(data))


@refused_with("version")
def wrong_version(d):
    m = json.loads((d / MANIFEST).read_text())
    m["format_version"] = FORMAT_VERSION + 1
    (d / MANIFEST).write_text(json.dumps(m))


@refused_with("manifest")
def wrong_format(d):
    m = json.loads((d / MANIFEST).read_text())
    m["format"] = "something.else"
    (d / MANIFEST).write_text(json.dumps(m))


def _rewrite_state(d, edit_arrays, edit_members=True):
    """Tamper consistently: rewrite the npz and re-sign it in the manifest."""
    f, m = _state_file(d)
    with np.load(f, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    edit_arrays(arrays)
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    data = buf.getvalue()
    f.write_bytes(data)
    m["sha256"] = hashlib.sha256(data).hexdigest()
    m["state_bytes"] = len(data)
    if edit_members:
        m["members"] = {k: {"shape": list(v.shape), "dtype": v.dtype.str}
                        for k, v in arrays.items()}
    (d / MANIFEST).write_text(json.dumps(m))


@refused_with("lacks")
def missing_member(d):
    _rewrite_state(d, lambda a: a.pop("task.A"))


@refused_with("missing")
def member_missing_from_npz(d):
    _rewrite_state(d, lambda a: a.pop("priors.alpha"), edit_members=False)


@refused_with("shape")
def inconsistent_shapes(d):
    def edit(a):
        a["task.A"] = a["task.A"][:, :1]
    _rewrite_state(d, edit)


@refused_with("non-finite")
def non_finite(d):
    def edit(a):
        a["priors.alpha"] = a["priors.alpha"].copy()
        a["priors.alpha"][0, 0] = np.nan
    _rewrite_state(d, edit)


@refused_with("projection")
def bad_metric_projection(d):
    def edit(a):
        a["standardizer.projection"] = a["standardizer.projection"][:, :2]
    _rewrite_state(d, edit)


@refused_with("disagrees")
def metric_without_its_projection(d):
    _rewrite_state(d, lambda a: a.pop("standardizer.projection"))


@refused_with("JSON")
def garbage_manifest(d):
    (d / MANIFEST).write_bytes(b"\x00\xff not json")


@refused_with("cannot read")
def missing_state_file(d):
    f, _ = _state_file(d)
    os.unlink(f)


@refused_with("invalid state file")
def path_traversal(d):
    m = json.loads((d / MANIFEST).read_text())
    m["state_file"] = "../elsewhere.npz"
    (d / MANIFEST).write_text(json.dumps(m))


@pytest.mark.parametrize("case", list(DAMAGES))
def test_damaged_files_are_refused(tmp_path, case, small_learner):
    damage, message = DAMAGES[case]
    learner, _probe = small_learner(metric="within_class")
    save_learner(learner, tmp_path)
    damage(tmp_path)
    with pytest.raises(ModelFileError, match=message):
        load_learner(tmp_path)
    live, _ = small_learner(seed=5)
    before = live.status()
    with pytest.raises(ModelFileError):
        live.load(tmp_path)
    assert live.status() == before


def test_prior_reliability_survives_the_round_trip(tmp_path, small_learner):
    learner, _ = small_learner()
    save_learner(learner, tmp_path)
    before = learner._bank.loo_auc()
    after = load_learner(tmp_path)._bank.loo_auc()
    assert np.array_equal(before[0], after[0])
    assert np.array_equal(before[1], after[1])
    assert np.all(np.isfinite(after[1]))


def test_state_holds_no_object_arrays(tmp_path, small_learner):
    learner, _ = small_learner()
    save_learner(learner, tmp_path)
    arrays, meta = read_state(tmp_path)
    assert all(a.dtype != object for a in arrays.values())
    assert meta["task"] == "hybrid"


def test_unwritable_directory_is_a_clear_error(tmp_path, small_learner):
    learner, _ = small_learner()
    target = tmp_path / "file"
    target.write_text("not a directory")
    with pytest.raises(ModelFileError):
        save_learner(learner, target)



@pytest.mark.parametrize("name", ["shipped-hybrid", "no-transfer"])
def test_a_format_2_store_of_the_earlier_layout_loads_and_continues_identically(tmp_path, name):
    """Stores saved before the exact learner (with every retired option at the value now
    fixed) load, answer the same, learn the same next sample and save again (format 3).
    The refit-mode hybrid is rebuilt from its samples: the same model but for the sigma term
    the old learner added to every class alike, so its scores match up to one common shift."""
    expected = json.loads((FORMAT2 / "expected.json").read_text())
    want = expected["stores"][name]
    shutil.copytree(FORMAT2 / name, tmp_path / name)
    learner = load_learner(tmp_path / name)
    ignored = {"model_version": None, "n_task_samples": None, "samples_per_class": None}
    assert learner.status() | ignored == want["status"]

    def same_scores(got, saved, tol):
        got, saved = np.asarray(got), np.asarray(saved)
        if name == "shipped-hybrid":
            got, saved = got - got.mean(), saved - saved.mean()
        return np.allclose(got, saved, rtol=tol, atol=tol)

    for x, scores, label, weights in zip(expected["probe"], want["scores"], want["labels"],
                                         want["weights"], strict=True):
        answer = learner.classify(np.asarray(x))
        assert answer.label == label
        assert same_scores(answer.scores, scores, 1e-9)
        assert np.allclose(answer.prior_weights, weights, rtol=1e-9, atol=1e-9)
    out = learner.add_sample(np.asarray(expected["next_x"]), expected["next_label"])
    assert out.predicted_label == want["next_prediction"]
    for x, scores in zip(expected["probe"], want["scores_after_next"], strict=True):
        assert same_scores(learner.classify(np.asarray(x)).scores, scores, 1e-9)
    learner.save(tmp_path / name)
    assert json.loads((tmp_path / name / MANIFEST).read_text())["format_version"] == 3
    assert load_learner(tmp_path / name).status() == learner.status()


def _rewrite_task_config(directory, change):
    """Edit the task config JSON inside a store's npz, keeping the manifest consistent."""
    f, m = _state_file(directory)
    with np.load(f, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    task = json.loads(str(arrays["task.config"]))
    change(task)
    arrays["task.config"] = np.asarray(json.dumps(task))
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    data = buf.getvalue()
    f.write_bytes(data)
    m.update(sha256=hashlib.sha256(data).hexdigest(), state_bytes=len(data),
             members={k: {"shape": list(v.shape), "dtype": v.dtype.str}
                      for k, v in arrays.items()})
    (directory / MANIFEST).write_text(json.dumps(m))


def test_a_format_2_task_this_library_cannot_reproduce_is_refused(tmp_path):
    """The paper's PA-step hybrid, or a refit task whose refits were spaced out, cannot be
    rebuilt exactly: refused with what to do, nothing installed."""
    shutil.copytree(FORMAT2 / "paper-hybrid", tmp_path / "paper")
    with pytest.raises(ModelFileError, match="train the priors again"):
        load_learner(tmp_path / "paper")
    shutil.copytree(FORMAT2 / "shipped-hybrid", tmp_path / "spaced")
    _rewrite_task_config(tmp_path / "spaced", lambda t: t.update(refit_max_samples=3))
    with pytest.raises(ModelFileError, match="can no longer reproduce"):
        load_learner(tmp_path / "spaced")


def test_a_saved_option_this_library_no_longer_offers_is_refused(tmp_path):
    shutil.copytree(FORMAT2 / "shipped-hybrid", tmp_path / "m")
    _rewrite_task_config(tmp_path / "m", lambda t: t["multikt"].update(solver="slsqp"))
    with pytest.raises(ModelFileError, match=r"solver='slsqp'.*no longer offers"):
        load_learner(tmp_path / "m")


def test_format_1_is_refused(tmp_path):
    shutil.copytree(FORMAT2 / "no-transfer", tmp_path / "m")
    m = json.loads((tmp_path / "m" / MANIFEST).read_text())
    m["format_version"] = 1
    (tmp_path / "m" / MANIFEST).write_text(json.dumps(m))
    with pytest.raises(ModelFileError, match="version 1 is not supported"):
        load_learner(tmp_path / "m")


