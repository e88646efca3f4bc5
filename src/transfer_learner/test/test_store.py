

import hashlib
import io
import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest
from transfer_learner.errors import ModelFileError
from transfer_learner.learner import LearnerConfig, TransferLearner
from transfer_learner.multikt import MultiKTConfig
from transfer_learner.online import HybridConfig
from transfer_learner.store import (
    FORMAT_VERSION,
    MANIFEST,
    encode_state,
    load_state,
    open_store,
    read_state,
    save_learner,
    write_state,
)

FORMAT2 = Path(__file__).parent / "data" / "format2"
"""Stores written by the library before its settings and persistence were reorganised."""


def load_learner(directory):
    """A fresh learner holding the state saved in directory."""
    learner = TransferLearner()
    learner.adopt(load_state(directory))
    return learner


def _learner(method="hybrid", n_task=10, seed=0, hybrid=None, metric="standard"):
    rng = np.random.default_rng(seed)
    centres = rng.normal(size=(8, 5)) * 3.0
    learner = TransferLearner(LearnerConfig(hybrid=hybrid or HybridConfig(), metric=metric))
    X = np.vstack([centres[c] + rng.normal(size=(12, 5)) for c in range(4)])
    learner.add_prior_samples(X, [f"p{c}" for c in range(4) for _ in range(12)],
                              [f"d{i}" for i in range(5)])
    learner.train_priors(gammas=(0.02, 0.1), cs=(1.0, 10.0))
    learner.reset_task(method)
    for t in range(n_task):
        c = 4 + t % 4
        learner.add_sample(centres[c] + rng.normal(size=5), f"new-{c}")
    return learner, rng.normal(size=(25, 5)) * 3.0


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
                                                                          metric):
    for method in ("hybrid", "no_transfer"):
        learner, probe = _learner(method, hybrid=hybrid, metric=metric)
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


def test_every_phase_round_trips(tmp_path):
    empty = TransferLearner()
    save_learner(empty, tmp_path / "empty")
    assert load_learner(tmp_path / "empty").status() == empty.status()
    collecting = TransferLearner()
    collecting.add_prior_samples(np.eye(3), ["a", "b", "a"])
    save_learner(collecting, tmp_path / "collecting")
    again = load_learner(tmp_path / "collecting")
    assert again.status() == collecting.status()
    learner, _ = _learner()
    learner.train_priors()
    save_learner(learner, tmp_path / "priors")
    assert load_learner(tmp_path / "priors").phase == "priors_trained"


def test_saving_again_replaces_atomically_and_cleans_up(tmp_path):
    learner, probe = _learner()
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


def test_load_into_a_live_learner_swaps_only_on_success(tmp_path):
    learner, probe = _learner()
    save_learner(learner, tmp_path / "good")
    other, _ = _learner(seed=3, n_task=3)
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
def test_damaged_files_are_refused(tmp_path, case):
    damage, message = DAMAGES[case]
    learner, _probe = _learner(metric="within_class")
    save_learner(learner, tmp_path)
    damage(tmp_path)
    with pytest.raises(ModelFileError, match=message):
        load_learner(tmp_path)
    live, _ = _learner(seed=5)
    before = live.status()
    with pytest.raises(ModelFileError):
        live.load(tmp_path)
    assert live.status() == before


def test_prior_reliability_survives_the_round_trip(tmp_path):
    learner, _ = _learner()
    save_learner(learner, tmp_path)
    before = learner._bank.loo_auc()
    after = load_learner(tmp_path)._bank.loo_auc()
    assert np.array_equal(before[0], after[0])
    assert np.array_equal(before[1], after[1])
    assert np.all(np.isfinite(after[1]))


def test_state_holds_no_object_arrays(tmp_path):
    learner, _ = _learner()
    save_learner(learner, tmp_path)
    arrays, meta = read_state(tmp_path)
    assert all(a.dtype != object for a in arrays.values())
    assert meta["task"] == "hybrid"


def test_unwritable_directory_is_a_clear_error(tmp_path):
    learner, _ = _learner()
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


# -- a save touches only what it wrote; a damaged store is refused, never written over --

def _snapshot(directory):
    """Every file under directory with its bytes (to prove a refusal changed nothing)."""
    return {str(p.relative_to(directory)): p.read_bytes()
            for p in sorted(directory.rglob("*")) if p.is_file()}


def test_save_into_a_foreign_directory_is_refused_and_changes_nothing(tmp_path):
    learner, _ = _learner()
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    (other / "state-1-0123456789abcdef.npz").write_bytes(b"someone else's state")
    before = _snapshot(other)
    with pytest.raises(ModelFileError, match=r"did not write|no manifest\.json") as err:
        save_learner(learner, other)
    assert str(other) in str(err.value) and "empty or new directory" in str(err.value)
    assert _snapshot(other) == before


def test_save_into_a_system_directory_is_refused_before_writing(monkeypatch):
    import transfer_learner.store as store

    def never(*_args):
        raise AssertionError("a refused save must not write")

    monkeypatch.setattr(store, "atomic_write", never)
    learner, _ = _learner(n_task=1)
    with pytest.raises(ModelFileError, match="did not write"):
        save_learner(learner, "/")


def test_save_into_a_store_with_another_manifest_format_is_refused(tmp_path):
    learner, _ = _learner(n_task=2)
    (tmp_path / MANIFEST).write_text(json.dumps({"format": "other.tool", "files": ["a"]}))
    before = _snapshot(tmp_path)
    with pytest.raises(ModelFileError, match=r"not a transfer_learner\.model manifest"):
        save_learner(learner, tmp_path)
    assert _snapshot(tmp_path) == before


@pytest.mark.parametrize("damage", ["manifest removed", "garbage manifest", "newer format",
                                    "state truncated", "state removed"])
def test_save_over_a_damaged_store_is_refused_and_changes_nothing(tmp_path, damage):
    learner, probe = _learner(n_task=3)
    save_learner(learner, tmp_path)
    state, manifest = _state_file(tmp_path)
    if damage == "manifest removed":
        (tmp_path / MANIFEST).unlink()
    elif damage == "garbage manifest":
        (tmp_path / MANIFEST).write_bytes(b"{\x00")
    elif damage == "newer format":
        (tmp_path / MANIFEST).write_text(json.dumps({**manifest, "format_version": 99}))
    elif damage == "state truncated":
        state.write_bytes(state.read_bytes()[:100])
    else:
        state.unlink()
    before = _snapshot(tmp_path)
    learner.add_sample(probe[0], "later")
    with pytest.raises(ModelFileError, match="save refused"):
        save_learner(learner, tmp_path)
    assert _snapshot(tmp_path) == before


def test_a_save_in_its_own_store_keeps_files_it_did_not_write(tmp_path):
    learner, probe = _learner(n_task=3)
    save_learner(learner, tmp_path)
    copied = tmp_path / "state-3-fedcba9876543210.npz"  # a user's copy, named like ours
    copied.write_bytes(b"kept")
    (tmp_path / "README").write_text("my notes")
    for x in probe[:3]:
        learner.add_sample(x, "later")
        save_learner(learner, tmp_path)
    state, _ = _state_file(tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        [MANIFEST, state.name, copied.name, "README"])
    assert copied.read_bytes() == b"kept"
    assert load_learner(tmp_path).status() == learner.status()


def test_a_state_file_left_by_an_interrupted_save_is_removed_by_the_next(tmp_path, monkeypatch):
    import transfer_learner.store as store

    learner, probe = _learner(n_task=3)
    save_learner(learner, tmp_path)
    first, _ = _state_file(tmp_path)
    real_write = store.atomic_write

    def crash_at_manifest(path, data):
        if path.name == MANIFEST:
            raise OSError("killed before the commit")
        real_write(path, data)

    monkeypatch.setattr(store, "atomic_write", crash_at_manifest)
    learner.add_sample(probe[0], "later")
    with pytest.raises(ModelFileError):
        save_learner(learner, tmp_path)
    orphans = sorted(p.name for p in tmp_path.glob("state-*.npz") if p != first)
    assert len(orphans) == 1  # the interrupted save's state file, the old model intact
    assert load_learner(tmp_path).model_version == learner.model_version - 1
    monkeypatch.setattr(store, "atomic_write", real_write)
    learner.add_sample(probe[1], "later")
    save_learner(learner, tmp_path)
    state, _ = _state_file(tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([MANIFEST, state.name])


def test_open_store_refuses_state_files_without_their_manifest(tmp_path):
    learner, _ = _learner(n_task=2)
    save_learner(learner, tmp_path)
    (tmp_path / MANIFEST).unlink()
    before = _snapshot(tmp_path)
    with pytest.raises(ModelFileError, match=r"no manifest\.json") as err:
        open_store(tmp_path)
    message = str(err.value)
    assert str(tmp_path) in message and "nothing in it was changed" in message
    assert "\n" not in message
    assert _snapshot(tmp_path) == before


def test_open_store_starts_fresh_only_on_an_empty_or_new_directory(tmp_path):
    assert open_store(tmp_path / "new") == (None, [])
    assert not (tmp_path / "new").exists()
    assert open_store(tmp_path) == (None, [])
    (tmp_path / "photo.jpg").write_bytes(b"\xff\xd8")
    with pytest.raises(ModelFileError, match=r"did not write: photo\.jpg"):
        open_store(tmp_path)


def test_open_store_removes_only_its_own_temp_files(tmp_path):
    learner, _ = _learner(n_task=2)
    save_learner(learner, tmp_path)
    ours = [".manifest.json.a1b2_c3d.tmp", f".{_state_file(tmp_path)[0].name}.zz99zz99.tmp",
            ".state-7-0123456789abcdef.npz.abcdefgh.tmp"]
    theirs = ["notes.tmp", ".manifest.json.tmp", ".other.json.abcdefgh.tmp",
              ".state-7-0123456789abcdef.npz.abcdefgh.tmp.bak"]
    for name in ours + theirs:
        (tmp_path / name).write_bytes(b"partial")
    loaded, removed = open_store(tmp_path)
    assert loaded is not None and loaded.model_version == learner.model_version
    assert sorted(removed) == sorted(ours)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        [MANIFEST, _state_file(tmp_path)[0].name, *theirs])


def test_open_store_with_only_temp_files_starts_fresh_and_removes_them(tmp_path):
    (tmp_path / ".state-0-0123456789abcdef.npz.k2j4h5g6.tmp").write_bytes(b"partial")
    assert open_store(tmp_path) == (None, [".state-0-0123456789abcdef.npz.k2j4h5g6.tmp"])
    assert list(tmp_path.iterdir()) == []


def test_a_damaged_store_is_refused_at_start_naming_the_file(tmp_path):
    learner, _ = _learner(n_task=2)
    save_learner(learner, tmp_path)
    state, _ = _state_file(tmp_path)
    data = bytearray(state.read_bytes())
    data[len(data) // 2] ^= 1
    state.write_bytes(bytes(data))
    (tmp_path / ".manifest.json.abcdefgh.tmp").write_bytes(b"x")
    before = _snapshot(tmp_path)
    with pytest.raises(ModelFileError, match=f"{state.name} fails its SHA-256 check"):
        open_store(tmp_path)
    assert _snapshot(tmp_path) == before  # not even its temp files are removed


# -- reading never blocks or inflates without bound --

def _refusal_without_blocking(load, fifo):
    """The ModelFileError message of load(); a load blocked on the FIFO gives None instead."""
    import threading

    outcome = []

    def run():
        try:
            load()
        except ModelFileError as exc:
            outcome.append(str(exc))

    reader = threading.Thread(target=run, daemon=True)
    reader.start()
    reader.join(timeout=20)
    if reader.is_alive():  # blocked in open(): give it a writer so the test process can exit
        os.close(os.open(fifo, os.O_WRONLY))
        reader.join()
        return None
    return outcome[0] if outcome else ""


def test_a_fifo_state_file_is_refused_without_blocking(tmp_path):
    learner, _ = _learner(n_task=2)
    save_learner(learner, tmp_path)
    state, _ = _state_file(tmp_path)
    state.unlink()
    os.mkfifo(state)
    message = _refusal_without_blocking(lambda: load_learner(tmp_path), state)
    assert message is not None, "reading the state file blocked on a FIFO"
    assert "FIFO" in message and state.name in message


def test_a_fifo_manifest_is_refused_without_blocking(tmp_path):
    os.mkfifo(tmp_path / MANIFEST)
    message = _refusal_without_blocking(lambda: load_learner(tmp_path), tmp_path / MANIFEST)
    assert message is not None, "reading the manifest blocked on a FIFO"
    assert "FIFO" in message and MANIFEST in message


def test_a_state_member_that_inflates_past_its_manifest_size_is_refused(tmp_path):
    learner, _ = _learner(n_task=2)
    save_learner(learner, tmp_path)
    f, m = _state_file(tmp_path)
    with np.load(f, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    shape = list(arrays["prior.X"].shape)
    arrays["prior.X"] = np.zeros((4000, 1000))  # 32 MB of zeros, deflated to ~30 kB
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    data = buf.getvalue()
    assert len(data) < 1_000_000
    f.write_bytes(data)
    m.update(sha256=hashlib.sha256(data).hexdigest(), state_bytes=len(data))
    m["members"]["prior.X"]["shape"] = shape  # the manifest still describes the real size
    (tmp_path / MANIFEST).write_text(json.dumps(m))
    with pytest.raises(ModelFileError, match="inflates to"):
        load_learner(tmp_path)


def test_encode_then_write_equals_save(tmp_path):
    learner, _ = _learner(n_task=2)
    state = encode_state(learner.snapshot())
    write_state(state, tmp_path / "a")
    save_learner(learner, tmp_path / "b")
    assert read_state(tmp_path / "a")[1] == read_state(tmp_path / "b")[1]
    a, b = (_state_file(tmp_path / d)[0].read_bytes() for d in "ab")
    assert a == b


def test_a_store_loaded_under_another_metric_setting_saves_loadably(tmp_path):
    """The live config's metric may differ from the loaded priors'; a save writes the
    priors' own, so the store stays loadable (it was refused as inconsistent)."""
    learner, probe = _learner(metric="within_class")
    learner.save(tmp_path / "a")
    other = TransferLearner(LearnerConfig(metric="standard"))
    other.load(tmp_path / "a")
    other.save(tmp_path / "b")
    again = load_learner(tmp_path / "b")
    assert again.classify(probe[0]) == learner.classify(probe[0])
