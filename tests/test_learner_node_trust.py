"""The learner node never loses or overwrites stored files, and file I/O never stalls it."""

from __future__ import annotations

import contextlib
import json
import os
import subprocess
import threading
from pathlib import Path

import pytest

from experiments.datasets import simulated_descriptors

pytestmark = pytest.mark.ros

LEARNER = "/transfer_learner/"
NODE = ("transfer_learner", "transfer_learner_node")


def _srv(name):
    import tactile_interfaces.srv as srv

    return getattr(srv, name)


def _snapshot(directory: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(directory.iterdir()) if p.is_file()}


def _saved_store(directory: Path):
    """A store of a learner with trained priors and a small task (written by the library)."""
    from transfer_learner.learner import TransferLearner
    from transfer_learner.store import save_learner

    X, labels, names = simulated_descriptors(["red ball", "apple", "soap"], 6, seed=3)
    learner = TransferLearner()
    learner.add_prior_samples(X, labels, names)
    learner.train_priors()
    learner.reset_task("hybrid")
    Xn, ln, _ = simulated_descriptors(["spray", "toothbrush"], 2, seed=4)
    for x, label in zip(Xn, ln, strict=True):
        learner.add_sample(x, label, names)
    save_learner(learner, directory)
    return learner, list(names), Xn


def test_node_refuses_to_start_on_a_store_without_its_manifest(start_node, tmp_path):
    models = tmp_path / "models"
    _saved_store(models)
    (models / "manifest.json").unlink()
    before = _snapshot(models)
    proc = start_node(*NODE, "-p", f"model_dir:={models}")
    try:
        code = proc.wait(timeout=30)
    except subprocess.TimeoutExpired:
        pytest.fail("the node started on a store whose manifest.json was removed")
    assert code == 1
    log = next(tmp_path.glob("transfer_learner_node-*.log")).read_text()
    refusal = [line for line in log.splitlines() if "cannot start" in line]
    assert len(refusal) == 1, log
    assert str(models) in refusal[0] and "no manifest.json" in refusal[0]
    assert _snapshot(models) == before


def test_node_resumes_and_removes_only_its_own_temp_files(start_node, client, tmp_path):
    models = tmp_path / "models"
    learner, _, _ = _saved_store(models)
    ours = [".manifest.json.k3j5h7g9.tmp", ".state-9-0123456789abcdef.npz.abcd_123.tmp"]
    theirs = ["notes.tmp", ".manifest.json.tmp"]
    for name in ours + theirs:
        (models / name).write_bytes(b"partial")
    start_node(*NODE, "-p", f"model_dir:={models}")
    status = client.call_retrying(_srv("GetStatus"), LEARNER + "get_status")
    assert status.phase == "task" and status.model_version == learner.model_version
    left = {p.name for p in models.iterdir()}
    assert not left & set(ours)
    assert set(theirs) <= left


def test_save_models_to_a_foreign_directory_is_refused_and_leaves_it_untouched(
        start_node, client, tmp_path):
    start_node(*NODE)
    client.call_retrying(_srv("GetStatus"), LEARNER + "get_status")
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "manifest.json").write_text(json.dumps({"project": "someone else's"}))
    (foreign / "state-1-0123456789abcdef.npz").write_bytes(b"another store's state")
    (foreign / "photo.jpg").write_bytes(b"\xff\xd8\xff")
    before = _snapshot(foreign)
    res = client.call(_srv("SaveModels"), LEARNER + "save_models", directory=str(foreign))
    assert not res.success
    assert str(foreign) in res.message and "manifest" in res.message
    assert _snapshot(foreign) == before
    fresh = tmp_path / "fresh"
    for _ in range(2):  # a new directory, then the learner's own store
        res = client.call(_srv("SaveModels"), LEARNER + "save_models", directory=str(fresh))
        assert res.success, res.message


def test_load_models_of_a_fifo_state_file_is_refused_promptly(start_node, client, tmp_path):
    start_node(*NODE)
    client.call_retrying(_srv("GetStatus"), LEARNER + "get_status")
    good = tmp_path / "good"
    _, names, probes = _saved_store(good)
    assert client.call(_srv("LoadModels"), LEARNER + "load_models", directory=str(good)).success
    piped = tmp_path / "piped"
    _saved_store(piped)
    state = piped / json.loads((piped / "manifest.json").read_text())["state_file"]
    state.unlink()
    os.mkfifo(state)
    try:
        res = client.call(_srv("LoadModels"), LEARNER + "load_models", directory=str(piped),
                          timeout_s=20)
    except TimeoutError:
        with contextlib.suppress(OSError):  # release the blocked reader
            os.close(os.open(state, os.O_WRONLY | os.O_NONBLOCK))
        pytest.fail("load_models blocked on a FIFO state file")
    assert not res.success and "FIFO" in res.message and state.name in res.message
    assert client.call(_srv("GetStatus"), LEARNER + "get_status", timeout_s=10).phase == "task"
    out = client.call(_srv("Classify"), LEARNER + "classify", timeout_s=10,
                      values=list(probes[0]), names=names)
    assert out.success, out.message


@pytest.fixture
def node_in_process(tmp_path, domain_id):
    """A TransferLearnerNode in this process (not spun), with model_dir set."""
    import rclpy
    from transfer_learner.node import TransferLearnerNode

    rclpy.init(domain_id=domain_id,
               args=["--ros-args", "-p", f"model_dir:={tmp_path / 'models'}"])
    node = TransferLearnerNode()
    yield node
    node.destroy_node()
    rclpy.try_shutdown()


def _blocked(monkeypatch, module, name):
    """Make module.name wait until released; returns (entered, release) events."""
    real = getattr(module, name)
    entered, release = threading.Event(), threading.Event()

    def wait_then_call(*args, **kwargs):
        entered.set()
        release.wait(timeout=30)
        return real(*args, **kwargs)

    monkeypatch.setattr(module, name, wait_then_call)
    return entered, release


def _assert_lock_free_inside(node, blocked, action, what):
    """Run action in a thread, held inside the blocked file access: the lock must be free."""
    entered, release = blocked
    worker = threading.Thread(target=action)
    worker.start()
    try:
        assert entered.wait(timeout=30), f"model_dir was never {what}"
        assert node._lock.acquire(blocking=False), f"model_dir is {what} under the lock"
        node._lock.release()
    finally:
        release.set()
        worker.join(timeout=30)


def test_the_learner_lock_is_free_while_model_files_are_written_or_read(
        node_in_process, monkeypatch, tmp_path):
    import transfer_learner.store as store

    from tactile_interfaces.msg import TextureDescriptor
    from tactile_interfaces.srv import LoadModels

    node = node_in_process
    msg = TextureDescriptor(values=[1.0, 2.0], names=["a", "b"], label="rough")
    _assert_lock_free_inside(node, _blocked(monkeypatch, store, "atomic_write"),
                             lambda: node._on_descriptor(msg), "written")
    assert node._status["n_prior_samples"] == 1
    assert (tmp_path / "models" / "manifest.json").is_file()

    monkeypatch.undo()
    _saved_store(tmp_path / "other")
    request = LoadModels.Request(directory=str(tmp_path / "other"))
    _assert_lock_free_inside(node, _blocked(monkeypatch, store, "read_regular_file"),
                             lambda: node._load_models(request, LoadModels.Response()), "read")
    assert node._status["phase"] == "task"


def test_a_store_damaged_while_running_is_not_written_over_and_is_reported(
        node_in_process, tmp_path):
    from tactile_interfaces.msg import TextureDescriptor
    from tactile_interfaces.srv import GetStatus

    node = node_in_process
    models = tmp_path / "models"
    sample = {"values": [1.0, 2.0], "names": ["a", "b"]}
    node._on_descriptor(TextureDescriptor(label="rough", **sample))
    (models / "manifest.json").unlink()
    before = _snapshot(models)
    node._on_descriptor(TextureDescriptor(label="smooth", **sample))
    assert _snapshot(models) == before
    status = node._get_status(GetStatus.Request(), GetStatus.Response())
    assert status.n_prior_samples == 2
    assert "not saved to model_dir" in status.message and "no manifest.json" in status.message
