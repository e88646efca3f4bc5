"""The learner node refuses bad descriptor files and unusable priors at once, saying why.

Every refusal names the file or the value and the problem (never "internal error"), no
request blocks an executor thread, and working priors stay installed and loadable.
"""

from __future__ import annotations

import io
import math
import os
import signal
import time
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from experiments.datasets import simulated_descriptors

pytestmark = pytest.mark.ros

PRIORS = ["red ball", "rough ball", "apple", "string ball"]
LEARNER = "/transfer_learner/"
TIMEOUT_S = 20.0


def _srv(name: str) -> Any:
    import tactile_interfaces.srv as srv

    return getattr(srv, name)


def call(client: Any, name: str, service: str, **fields: Any) -> Any:
    return client.call(_srv(name), LEARNER + service, timeout_s=TIMEOUT_S, **fields)


def table_arrays(X: np.ndarray, labels: list[str], names: tuple[str, ...]) -> dict[str, Any]:
    n = len(labels)
    return {
        "values": X, "names": np.array(names), "blocks": np.array(names),
        "labels": np.array(labels), "trial_ids": np.arange(n),
        "fingers": np.array(["ff,mf"] * n), "missing_fraction": np.zeros(n),
        "sources": np.array(["test"] * n),
    }


@pytest.fixture(scope="module")
def priors() -> dict[str, Any]:
    X, labels, names = simulated_descriptors(PRIORS, 8, seed=3)
    return {"X": X, "labels": list(labels), "names": tuple(names)}


def write_npz(path: Path, **arrays: Any) -> Path:
    np.savez(path, **arrays)
    return path


def deflated_table(path: Path, inflated_bytes: int) -> Path:
    """A table npz of a few MB whose ``values`` member inflates to ``inflated_bytes``."""
    rows = inflated_bytes // (8 * 30) + 1
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        header, {"descr": "<f8", "fortran_order": False, "shape": (rows, 30)})
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED, compresslevel=1) as archive:
        with archive.open("values.npy", "w", force_zip64=True) as member:
            member.write(header.getvalue())
            chunk = bytes(1 << 22)
            left = rows * 30 * 8
            while left > 0:
                member.write(chunk[: min(left, len(chunk))])
                left -= len(chunk)
        for key in ("names", "blocks", "labels", "fingers", "sources"):
            buf = io.BytesIO()
            np.save(buf, np.array(["x"]))
            archive.writestr(key + ".npy", buf.getvalue())
    return path


def bad_files(tmp_path: Path, priors: dict[str, Any]) -> dict[str, tuple[str, str]]:
    """case -> (descriptor_file, words its refusal must contain)."""
    from texture_features.table import MAX_TABLE_BYTES

    X, labels, names = priors["X"], priors["labels"], priors["names"]
    good = table_arrays(X, labels, names)
    os.mkfifo(tmp_path / "fifo.npz")
    (tmp_path / "empty.npz").write_bytes(b"")
    np.save(tmp_path / "values.npy", X)
    with open(tmp_path / "huge.npz", "wb") as f:  # sparse: nothing is written
        f.truncate(MAX_TABLE_BYTES + 1)
    cases = {
        "FIFO": ("fifo.npz", "FIFO"),
        "directory": (".", "directory"),
        "device": ("/dev/null", "character device"),
        "empty file": ("empty.npz", "is empty"),
        ".npy file": ("values.npy", "single .npy array, not an .npz"),
        "oversized file": ("huge.npz", f"more than the {MAX_TABLE_BYTES} bytes accepted"),
        "3-D values": (write_npz(tmp_path / "cube.npz", **{
            **good, "values": X.reshape(len(labels), 2, -1)}).name, "shape (32, 2, 15)"),
        "count mismatch": (write_npz(tmp_path / "count.npz", **{
            **good, "names": np.array(names[:29])}).name, "there are 29 names"),
        "wrong dtype": (write_npz(tmp_path / "dtype.npz", **{
            **good, "values": X.astype(str)}).name, "expected numbers"),
        "missing keys": (write_npz(tmp_path / "keys.npz", values=X, names=np.array(names)).name,
                         "missing array(s) blocks, labels"),
        "inflating npz": (deflated_table(tmp_path / "bomb.npz", MAX_TABLE_BYTES + 1).name,
                          "inflates to"),
    }
    return {case: (str(Path(tmp_path, file)) if not file.startswith("/") else file, words)
            for case, (file, words) in cases.items()}


def test_bad_descriptor_files_are_refused_at_once_naming_file_and_problem(
        start_node, client, tmp_path, priors) -> None:
    start_node("transfer_learner", "transfer_learner_node")
    before = client.call_retrying(_srv("GetStatus"), LEARNER + "get_status")
    assert before.success
    cases = bad_files(tmp_path, priors)
    # Four FIFO requests at once (each used to hold an executor thread until a writer
    # came), then the node must still answer everything.
    srv = _srv("TrainPriors")
    fifo_client = client.node.create_client(srv, LEARNER + "train_priors")
    assert fifo_client.wait_for_service(timeout_sec=TIMEOUT_S)
    client.spin_for(0.5)
    futures = [fifo_client.call_async(srv.Request(descriptor_file=cases["FIFO"][0]))
               for _ in range(4)]
    status = call(client, "GetStatus", "get_status")
    assert status.success and status.model_version == before.model_version
    client.spin_until(lambda: all(f.done() for f in futures), TIMEOUT_S, "the FIFO answers")
    for future in futures:
        res = future.result()
        assert not res.success
        assert "FIFO" in res.message or "already in progress" in res.message, res.message
    for case, (path, words) in cases.items():
        started = time.monotonic()
        res = call(client, "TrainPriors", "train_priors", descriptor_file=path)
        assert not res.success, case
        assert path in res.message and words in res.message, (case, res.message)
        assert "internal error" not in res.message.lower(), (case, res.message)
        assert time.monotonic() - started < TIMEOUT_S
    after = call(client, "GetStatus", "get_status")
    assert after.model_version == before.model_version and after.phase == "collecting_priors"


def test_unusable_priors_are_refused_and_the_working_ones_stay_loadable(
        start_node, client, tmp_path, priors) -> None:
    X, labels, names = priors["X"], priors["labels"], priors["names"]
    good = write_npz(tmp_path / "priors.npz", **table_arrays(X, labels, names))
    constant = write_npz(tmp_path / "constant.npz",
                         **table_arrays(np.ones_like(X), labels, names))
    model_dir = tmp_path / "models"
    proc = start_node("transfer_learner", "transfer_learner_node", "-p", f"model_dir:={model_dir}")
    client.call_retrying(_srv("GetStatus"), LEARNER + "get_status")
    trained = call(client, "TrainPriors", "train_priors", descriptor_file=str(good))
    assert trained.success, trained.message
    assert call(client, "ResetTask", "reset_task", method="hybrid").success
    for x, label in ((X[0], "t0"), (X[9], "t1")):
        assert call(client, "AddSample", "add_sample", values=list(x), names=list(names),
                    label=label).success
    before = call(client, "GetStatus", "get_status")
    probe = call(client, "Classify", "classify", values=list(X[3]), names=list(names))
    refusals = [
        (dict(cs=[5e-324]), "C 5e-324 is outside [1e-06, 1e+08]"),
        (dict(gammas=[1e308]), "gamma 1e+308 is outside [1e-09, 1000]"),
        (dict(gammas=[5e-324]), "gamma 5e-324 is outside [1e-09, 1000]"),
        (dict(gammas=[1000.0]), "no better than chance (0.25"),
        (dict(descriptor_file=str(constant)), "no better than chance (0.25"),
    ]
    for fields, words in refusals:
        res = call(client, "TrainPriors", "train_priors",
                    **{"descriptor_file": str(good), **fields})
        assert not res.success, fields
        assert words in res.message, (fields, res.message)
    for fields, _ in refusals[3:]:
        res = call(client, "TrainPriors", "train_priors",
                    **{"descriptor_file": str(good), **fields})
        assert "the previous priors are kept" in res.message
    after = call(client, "GetStatus", "get_status")
    assert (after.model_version, after.phase, list(after.samples_per_class)) == (
        before.model_version, "task", list(before.samples_per_class))
    again = call(client, "Classify", "classify", values=list(X[3]), names=list(names))
    assert again.success and all(math.isfinite(s) for s in again.scores)
    assert list(again.scores) == list(probe.scores)
    # What was saved is the working model, and the node starts from it.
    proc.send_signal(signal.SIGINT)
    proc.wait(timeout=TIMEOUT_S)
    start_node("transfer_learner", "transfer_learner_node", "-p", f"model_dir:={model_dir}")
    client.forget_services()
    resumed = client.call_retrying(_srv("GetStatus"), LEARNER + "get_status")
    assert (resumed.phase, list(resumed.priors)) == ("task", list(before.priors))
    back = call(client, "Classify", "classify", values=list(X[3]), names=list(names))
    assert np.allclose(back.scores, probe.scores, rtol=0, atol=1e-12)
