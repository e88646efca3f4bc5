"""The learner node over ROS 2: services, bad requests, durability across SIGKILL."""

from __future__ import annotations

import math
import signal
from pathlib import Path

import numpy as np
import pytest

from experiments.datasets import simulated_descriptors

pytestmark = pytest.mark.ros

PRIORS = ["red ball", "rough ball", "apple", "string ball"]
NEW = ["spray", "soap", "toothbrush"]


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    from texture_features.table import DescriptorTable

    X, labels, names = simulated_descriptors(PRIORS, 8, seed=3)
    table = DescriptorTable.from_rows(X, names, labels, "test")
    path = table.save(tmp_path_factory.mktemp("tables") / "priors.npz")
    Xn, ln, _ = simulated_descriptors(NEW, 4, seed=4)
    return {"table": str(path), "names": list(names), "X_new": Xn, "labels_new": ln}


def _srv(name):
    import tactile_interfaces.srv as srv

    return getattr(srv, name)


def call(client, name, **fields):
    service = {
        "TrainPriors": "train_priors", "AddSample": "add_sample", "Classify": "classify",
        "ResetTask": "reset_task", "SaveModels": "save_models", "LoadModels": "load_models",
        "GetStatus": "get_status",
    }[name]
    return client.call(_srv(name), "/transfer_learner/" + service, **fields)


def _train_task(client, data, n_new=None):
    res = call(client, "TrainPriors", descriptor_file=data["table"])
    assert res.success, res.message
    assert sorted(res.priors) == sorted(PRIORS)
    assert res.n_samples == len(PRIORS) * 8
    assert 0.0 <= res.selection_accuracy <= 1.0
    assert res.gamma > 0 and res.c > 0
    assert call(client, "ResetTask", method="hybrid").success
    count = len(data["labels_new"]) if n_new is None else n_new
    for x, label in list(zip(data["X_new"], data["labels_new"], strict=True))[:count]:
        r = call(client, "AddSample", values=list(x), names=data["names"], label=label)
        assert r.success, r.message


def test_learner_serves_training_and_classification(start_node, client, data):
    start_node("transfer_learner", "transfer_learner_node")
    # The first request can be lost while discovery settles; get_status is idempotent.
    status = client.call_retrying(_srv("GetStatus"), "/transfer_learner/get_status")
    assert status.success and status.phase == "collecting_priors"
    _train_task(client, data)
    status = call(client, "GetStatus")
    assert status.phase == "task"
    assert sorted(status.classes) == sorted(NEW)
    assert sum(status.samples_per_class) == len(data["labels_new"])
    res = call(client, "Classify", values=list(data["X_new"][0]), names=data["names"])
    assert res.success, res.message
    assert res.label in NEW
    assert len(res.scores) == len(res.classes) == len(NEW)
    assert 0.0 < res.confidence <= 1.0
    assert list(res.priors) and len(res.prior_weights) == len(res.priors)


def test_every_bad_request_is_refused_and_changes_nothing(start_node, client, data, tmp_path):
    start_node("transfer_learner", "transfer_learner_node")
    names = data["names"]
    d = len(names)
    # Wrong phase first: nothing trained yet.
    wrong_phase = call(client, "AddSample", values=[0.0] * d, names=names, label="spray")
    assert not wrong_phase.success and "phase" in wrong_phase.message
    assert not call(client, "ResetTask", method="hybrid").success
    missing = call(client, "TrainPriors", descriptor_file=str(tmp_path / "nope.npz"))
    assert not missing.success and "nope.npz" in missing.message
    _train_task(client, data, n_new=3)
    before = call(client, "GetStatus")
    x = list(data["X_new"][0])
    bad = {
        "wrong length": dict(values=x[:-1], names=names[:-1], label="spray"),
        "NaN": dict(values=[math.nan, *x[1:]], names=names, label="spray"),
        "inf": dict(values=[math.inf, *x[1:]], names=names, label="spray"),
        "empty": dict(values=[], names=[], label="spray"),
        "empty label": dict(values=x, names=names, label=""),
        "renamed": dict(values=x, names=["zzz", *names[1:]], label="spray"),
        "oversized": dict(values=[0.0] * 70000, names=[], label="spray"),
    }
    for case, fields in bad.items():
        r = call(client, "AddSample", **fields)
        assert not r.success, case
        assert r.message, case
    for case, fields in [("NaN", dict(values=[math.nan, *x[1:]], names=names)),
                         ("wrong length", dict(values=x[:3], names=[]))]:
        r = call(client, "Classify", **fields)
        assert not r.success and r.message, case
    assert not call(client, "ResetTask", method="magic").success
    assert not call(client, "LoadModels", directory=str(tmp_path / "none")).success
    assert not call(client, "LoadModels", directory="").success
    assert not call(client, "SaveModels", directory="").success
    corrupt = tmp_path / "corrupt"
    corrupt.mkdir()
    (corrupt / "manifest.json").write_text("{not json")
    r = call(client, "LoadModels", directory=str(corrupt))
    assert not r.success and "manifest" in r.message.lower()
    assert not call(client, "TrainPriors", descriptor_file=data["table"], selection="magic").success
    after = call(client, "GetStatus")
    assert after.model_version == before.model_version
    assert list(after.samples_per_class) == list(before.samples_per_class)
    assert call(client, "Classify", values=x, names=names).success  # still serving


def test_restart_after_sigkill_resumes_exactly(start_node, client, data, tmp_path):
    model_dir = tmp_path / "models"
    proc = start_node("transfer_learner", "transfer_learner_node", "-p", f"model_dir:={model_dir}")
    _train_task(client, data, n_new=6)
    before = call(client, "GetStatus")
    probes = [call(client, "Classify", values=list(x), names=data["names"])
              for x in data["X_new"][6:]]
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=10)
    start_node("transfer_learner", "transfer_learner_node", "-p", f"model_dir:={model_dir}")
    client.forget_services()
    after = client.call_retrying(_srv("GetStatus"), "/transfer_learner/get_status")
    assert after.phase == before.phase == "task"
    assert list(after.classes) == list(before.classes)
    assert list(after.samples_per_class) == list(before.samples_per_class)
    assert after.model_version >= before.model_version
    for x, p in zip(data["X_new"][6:], probes, strict=True):
        q = call(client, "Classify", values=list(x), names=data["names"])
        assert q.label == p.label
        assert np.allclose(q.scores, p.scores, rtol=0, atol=1e-12)
    assert Path(model_dir, "manifest.json").is_file()
