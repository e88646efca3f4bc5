"""The model store never touches what it did not write, refuses a damaged store instead of
writing over it, and never blocks or inflates without bound while reading."""

import hashlib
import io
import json
import os

import numpy as np
import pytest
from transfer_learner.errors import ModelFileError
from transfer_learner.learner import LearnerConfig, TransferLearner
from transfer_learner.store import (
    MANIFEST,
    encode_state,
    open_store,
    read_manifest,
    read_state,
    save_learner,
    write_state,
)


def _state(directory):
    """The state file a valid store's manifest names, and the manifest."""
    manifest = read_manifest(directory)
    return directory / manifest["state_file"], manifest


def _reloaded(directory):
    """A fresh learner loaded from directory."""
    learner = TransferLearner()
    learner.load(directory)
    return learner


# -- a save touches only what it wrote; a damaged store is refused, never written over --

def _snapshot(directory):
    """Every file under directory with its bytes (to prove a refusal changed nothing)."""
    return {str(p.relative_to(directory)): p.read_bytes()
            for p in sorted(directory.rglob("*")) if p.is_file()}


def test_save_into_a_foreign_directory_is_refused_and_changes_nothing(tmp_path, small_learner):
    learner, _ = small_learner()
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    (other / "state-1-0123456789abcdef.npz").write_bytes(b"someone else's state")
    before = _snapshot(other)
    with pytest.raises(ModelFileError, match=r"did not write|no manifest\.json") as err:
        save_learner(learner, other)
    assert str(other) in str(err.value) and "empty or new directory" in str(err.value)
    assert _snapshot(other) == before


def test_save_into_a_system_directory_is_refused_before_writing(monkeypatch, small_learner):
    import transfer_learner.store as store

    def never(*_args):
        raise AssertionError("a refused save must not write")

    monkeypatch.setattr(store, "atomic_write", never)
    learner, _ = small_learner(n_task=1)
    with pytest.raises(ModelFileError, match="did not write"):
        save_learner(learner, "/")


def test_save_into_a_store_with_another_manifest_format_is_refused(tmp_path, small_learner):
    learner, _ = small_learner(n_task=2)
    (tmp_path / MANIFEST).write_text(json.dumps({"format": "other.tool", "files": ["a"]}))
    before = _snapshot(tmp_path)
    with pytest.raises(ModelFileError, match=r"not a transfer_learner\.model manifest"):
        save_learner(learner, tmp_path)
    assert _snapshot(tmp_path) == before


@pytest.mark.parametrize("damage", ["manifest removed", "garbage manifest", "newer format",
                                    "state truncated", "state removed"])
def test_save_over_a_damaged_store_is_refused_and_changes_nothing(tmp_path, damage, small_learner):
    learner, probe = small_learner(n_task=3)
    save_learner(learner, tmp_path)
    state, manifest = _state(tmp_path)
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


def test_a_save_in_its_own_store_keeps_files_it_did_not_write(tmp_path, small_learner):
    learner, probe = small_learner(n_task=3)
    save_learner(learner, tmp_path)
    copied = tmp_path / "state-3-fedcba9876543210.npz"  # a user's copy, named like ours
    copied.write_bytes(b"kept")
    (tmp_path / "README").write_text("my notes")
    for x in probe[:3]:
        learner.add_sample(x, "later")
        save_learner(learner, tmp_path)
    state, _ = _state(tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        [MANIFEST, state.name, copied.name, "README"])
    assert copied.read_bytes() == b"kept"
    assert _reloaded(tmp_path).status() == learner.status()


def test_a_state_file_left_by_an_interrupted_save_is_removed_by_the_next(tmp_path, monkeypatch,
                                                                          small_learner):
    import transfer_learner.store as store

    learner, probe = small_learner(n_task=3)
    save_learner(learner, tmp_path)
    first, _ = _state(tmp_path)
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
    assert _reloaded(tmp_path).model_version == learner.model_version - 1
    monkeypatch.setattr(store, "atomic_write", real_write)
    learner.add_sample(probe[1], "later")
    save_learner(learner, tmp_path)
    state, _ = _state(tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([MANIFEST, state.name])


def test_open_store_refuses_state_files_without_their_manifest(tmp_path, small_learner):
    learner, _ = small_learner(n_task=2)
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


def test_open_store_removes_only_its_own_temp_files(tmp_path, small_learner):
    learner, _ = small_learner(n_task=2)
    save_learner(learner, tmp_path)
    ours = [".manifest.json.a1b2_c3d.tmp", f".{_state(tmp_path)[0].name}.zz99zz99.tmp",
            ".state-7-0123456789abcdef.npz.abcdefgh.tmp"]
    theirs = ["notes.tmp", ".manifest.json.tmp", ".other.json.abcdefgh.tmp",
              ".state-7-0123456789abcdef.npz.abcdefgh.tmp.bak"]
    for name in ours + theirs:
        (tmp_path / name).write_bytes(b"partial")
    loaded, removed = open_store(tmp_path)
    assert loaded is not None and loaded.model_version == learner.model_version
    assert sorted(removed) == sorted(ours)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        [MANIFEST, _state(tmp_path)[0].name, *theirs])


def test_open_store_with_only_temp_files_starts_fresh_and_removes_them(tmp_path):
    (tmp_path / ".state-0-0123456789abcdef.npz.k2j4h5g6.tmp").write_bytes(b"partial")
    assert open_store(tmp_path) == (None, [".state-0-0123456789abcdef.npz.k2j4h5g6.tmp"])
    assert list(tmp_path.iterdir()) == []


def test_a_damaged_store_is_refused_at_start_naming_the_file(tmp_path, small_learner):
    learner, _ = small_learner(n_task=2)
    save_learner(learner, tmp_path)
    state, _ = _state(tmp_path)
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


def test_a_fifo_state_file_is_refused_without_blocking(tmp_path, small_learner):
    learner, _ = small_learner(n_task=2)
    save_learner(learner, tmp_path)
    state, _ = _state(tmp_path)
    state.unlink()
    os.mkfifo(state)
    message = _refusal_without_blocking(lambda: _reloaded(tmp_path), state)
    assert message is not None, "reading the state file blocked on a FIFO"
    assert "FIFO" in message and state.name in message


def test_a_fifo_manifest_is_refused_without_blocking(tmp_path):
    os.mkfifo(tmp_path / MANIFEST)
    message = _refusal_without_blocking(lambda: _reloaded(tmp_path), tmp_path / MANIFEST)
    assert message is not None, "reading the manifest blocked on a FIFO"
    assert "FIFO" in message and MANIFEST in message


def test_a_state_member_that_inflates_past_its_manifest_size_is_refused(tmp_path, small_learner):
    learner, _ = small_learner(n_task=2)
    save_learner(learner, tmp_path)
    f, m = _state(tmp_path)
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
        _reloaded(tmp_path)


def test_encode_then_write_equals_save(tmp_path, small_learner):
    learner, _ = small_learner(n_task=2)
    state = encode_state(learner.snapshot())
    write_state(state, tmp_path / "a")
    save_learner(learner, tmp_path / "b")
    assert read_state(tmp_path / "a")[1] == read_state(tmp_path / "b")[1]
    a, b = (_state(tmp_path / d)[0].read_bytes() for d in "ab")
    assert a == b


def test_a_store_loaded_under_another_metric_setting_saves_loadably(tmp_path, small_learner):
    """The live config's metric may differ from the loaded priors'; a save writes the
    priors' own, so the store stays loadable (it was refused as inconsistent)."""
    learner, probe = small_learner(metric="within_class")
    learner.save(tmp_path / "a")
    other = TransferLearner(LearnerConfig(metric="standard"))
    other.load(tmp_path / "a")
    other.save(tmp_path / "b")
    again = _reloaded(tmp_path / "b")
    assert again.classify(probe[0]) == learner.classify(probe[0])
