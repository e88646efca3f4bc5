"""/transfer_learner/recognize_object and /transfer_learner/fit_priors over ROS 2.

The simulator runs fast; this test plays the feature node: it answers each trial's end
event on /exploration/trial with a descriptor of the class it chose for the goal (or, to
test the timeout, with nothing), so the descriptors are known exactly.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import pytest

pytestmark = pytest.mark.ros

FAST_SIM = ("-p", "time_scale:=10.0", "-p", "sliding_duration_s:=0.5", "-p", "rest_s:=0.05")
RECOGNIZE = "/transfer_learner/recognize_object"
FIT = "/transfer_learner/fit_priors"
TIMEOUT_S = 30.0
NAMES = [f"f{i}" for i in range(8)]
PRIORS = ["p0", "p1", "p2", "p3"]
NEW = ["spray", "soap", "toothbrush"]


def _blobs(labels: list[str], n: int, seed: int, spread: float = 0.3) -> tuple[Any, list[str]]:
    rng = np.random.default_rng(seed)
    centres = rng.normal(size=(len(labels), len(NAMES))) * 3.0
    X = np.vstack([c + spread * rng.normal(size=(n, len(NAMES))) for c in centres])
    return X, [lab for lab in labels for _ in range(n)]


def _table(path, X, labels) -> str:
    from texture_features.table import DescriptorTable

    return str(DescriptorTable.from_rows(X, NAMES, labels, "test").save(path))


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    root = tmp_path_factory.mktemp("tables")
    Xp, lp = _blobs(PRIORS, 8, seed=1)
    Xn, ln = _blobs(NEW, 6, seed=2)
    Xbig, lbig = _blobs([f"b{i}" for i in range(10)], 60, seed=3, spread=1.0)
    return {"priors": _table(root / "priors.npz", Xp, lp),
            "big": _table(root / "big.npz", Xbig, lbig), "X_new": Xn, "labels_new": ln}


class FeatureStandIn:
    """Publishes a descriptor of ``values`` for each trial end, while ``values`` is set."""

    def __init__(self, client) -> None:
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        from tactile_interfaces.msg import ExplorationTrial, TextureDescriptor

        self.values: Any = None
        self.sent: list[int] = []
        self._msg = TextureDescriptor
        self._end = ExplorationTrial.PHASE_END
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        self._pub = client.node.create_publisher(
            TextureDescriptor, "/texture_features/descriptors", qos)
        client.node.create_subscription(ExplorationTrial, "/exploration/trial", self._on, qos)

    def _on(self, event) -> None:
        if event.phase != self._end or self.values is None:
            return
        self._pub.publish(self._msg(trial_id=event.trial_id, values=list(self.values),
                                    names=NAMES))
        self.sent.append(int(event.trial_id))


def _srv(name: str):
    import tactile_interfaces.srv as srv

    return getattr(srv, name)


def _graph(start_node, client, data, train: bool = True) -> FeatureStandIn:
    start_node("biotac_driver_sim", "biotac_sim_node", *FAST_SIM)
    start_node("transfer_learner", "transfer_learner_node")
    client.call_retrying(_srv("GetStatus"), "/transfer_learner/get_status")
    stand_in = FeatureStandIn(client)
    client.wait_for_subscribers("/texture_features/descriptors", 1)
    if train:
        res = client.call(_srv("TrainPriors"), "/transfer_learner/train_priors",
                          descriptor_file=data["priors"])
        assert res.success, res.message
        assert client.call(_srv("ResetTask"), "/transfer_learner/reset_task").success
        for x, label in zip(data["X_new"], data["labels_new"], strict=True):
            r = client.call(_srv("AddSample"), "/transfer_learner/add_sample", values=list(x),
                            names=NAMES, label=label)
            assert r.success, r.message
    return stand_in


def _status():
    from action_msgs.msg import GoalStatus

    return GoalStatus


def test_goal_feedback_result_and_learning_with_a_label(start_node, client, data):
    from tactile_interfaces.action import RecognizeObject

    stand_in = _graph(start_node, client, data)
    x = data["X_new"][6]  # a "soap" sample
    stand_in.values = x
    handle, feedback = client.goal(RecognizeObject, RECOGNIZE, object_name="apple", n_trials=3)
    assert handle.accepted
    status, result = client.wait_result(handle, TIMEOUT_S)
    assert status == _status().STATUS_SUCCEEDED, result.message
    assert result.success and result.label == "soap" and not result.unknown
    assert len(result.trial_ids) == 3 and set(result.trial_ids) <= set(stand_in.sent)
    client.spin_for(0.3)
    assert [(f.trial_id, f.trials_done, f.trials_total) for f in feedback] == [
        (i, k + 1, 3) for k, i in enumerate(result.trial_ids)]
    assert all(f.trial_label == "soap" for f in feedback)
    # Three identical descriptors: the mean is classify's answer for one.
    ref = client.call(_srv("Classify"), "/transfer_learner/classify", values=list(x), names=NAMES)
    assert list(result.classes) == list(ref.classes)
    assert np.allclose(result.scores, ref.scores)
    assert result.confidence == pytest.approx(ref.confidence)

    before = client.call(_srv("GetStatus"), "/transfer_learner/get_status")
    handle, _ = client.goal(RecognizeObject, RECOGNIZE, object_name="apple", n_trials=2,
                            label="soap")
    status, result = client.wait_result(handle, TIMEOUT_S)
    assert status == _status().STATUS_SUCCEEDED, result.message
    assert "learned 2 trial(s) as 'soap'" in result.message
    after = client.call(_srv("GetStatus"), "/transfer_learner/get_status")
    assert sum(after.samples_per_class) == sum(before.samples_per_class) + 2


def test_bad_goals_abort_with_the_reason(start_node, client, data):
    from tactile_interfaces.action import RecognizeObject

    stand_in = _graph(start_node, client, data, train=False)
    stand_in.values = data["X_new"][0]
    handle, _ = client.goal(RecognizeObject, RECOGNIZE, object_name="apple")
    status, result = client.wait_result(handle, TIMEOUT_S)
    assert status == _status().STATUS_ABORTED and "train the priors" in result.message
    res = client.call(_srv("TrainPriors"), "/transfer_learner/train_priors",
                      descriptor_file=data["priors"])
    assert res.success
    assert client.call(_srv("ResetTask"), "/transfer_learner/reset_task").success
    handle, _ = client.goal(RecognizeObject, RECOGNIZE, object_name="apple")
    status, result = client.wait_result(handle, TIMEOUT_S)
    assert status == _status().STATUS_ABORTED and "no classes yet" in result.message
    for fields, reason in [(dict(object_name="banana", label="soap"), "unknown object 'banana'"),
                           (dict(object_name="apple", n_trials=0), "n_trials must be in")]:
        handle, feedback = client.goal(RecognizeObject, RECOGNIZE, **fields)
        status, result = client.wait_result(handle, TIMEOUT_S)
        assert status == _status().STATUS_ABORTED, result.message
        assert reason in result.message and not result.success and feedback == []


def test_missing_descriptor_aborts_in_time_and_the_graph_keeps_serving(
        start_node, client, data):
    from tactile_interfaces.action import RecognizeObject

    stand_in = _graph(start_node, client, data)
    stand_in.values = None  # the feature node is silent
    start = time.monotonic()
    handle, _ = client.goal(RecognizeObject, RECOGNIZE, object_name="apple", n_trials=1,
                            descriptor_timeout_s=1.0)
    status, result = client.wait_result(handle, TIMEOUT_S)
    took = time.monotonic() - start
    assert status == _status().STATUS_ABORTED
    assert "no descriptor for trial(s)" in result.message
    assert "within 1 s" in result.message and "texture_features_node" in result.message
    assert took < 10.0  # the trial (~0.2 s) + the 1 s timeout + the round trips
    stand_in.values = data["X_new"][0]
    handle, _ = client.goal(RecognizeObject, RECOGNIZE, object_name="apple")
    status, result = client.wait_result(handle, TIMEOUT_S)
    assert status == _status().STATUS_SUCCEEDED and result.label == "spray", result.message
    assert client.call(_srv("GetStatus"), "/transfer_learner/get_status").success


def test_cancel_and_a_second_goal_while_one_runs(start_node, client, data):
    from tactile_interfaces.action import RecognizeObject
    from tactile_interfaces.msg import ExplorationTrial

    stand_in = _graph(start_node, client, data)
    events = client.collect(ExplorationTrial, "/exploration/trial")
    stand_in.values = data["X_new"][0]
    handle, feedback = client.goal(RecognizeObject, RECOGNIZE, object_name="apple", n_trials=40)
    second, _ = client.goal(RecognizeObject, RECOGNIZE, object_name="apple")
    assert handle.accepted and not second.accepted  # one object in the hand: one goal
    client.spin_until(lambda: len(feedback) >= 1, TIMEOUT_S, "the first trial's feedback")
    assert len(client.cancel_goal(handle, TIMEOUT_S).goals_canceling) == 1
    status, result = client.wait_result(handle, TIMEOUT_S)
    assert status == _status().STATUS_CANCELED and "cancelled after" in result.message
    client.spin_for(1.0)
    started = {e.trial_id for e in events if e.phase == ExplorationTrial.PHASE_START}
    assert len(started) < 15  # the hand's pending trials were dropped with the goal
    handle, _ = client.goal(RecognizeObject, RECOGNIZE, object_name="apple")
    status, result = client.wait_result(handle, TIMEOUT_S)
    assert status == _status().STATUS_SUCCEEDED, result.message


def test_fit_priors_feedback_cancel_keeps_the_previous_priors(start_node, client, data):
    from tactile_interfaces.action import FitPriors

    start_node("transfer_learner", "transfer_learner_node")
    client.call_retrying(_srv("GetStatus"), "/transfer_learner/get_status")
    handle, feedback = client.goal(FitPriors, FIT, descriptor_file=data["priors"],
                                   gammas=[0.01, 0.1, 1.0], cs=[1.0, 10.0])
    status, result = client.wait_result(handle, TIMEOUT_S)
    assert status == _status().STATUS_SUCCEEDED, result.message
    assert result.success and sorted(result.priors) == PRIORS and result.n_samples == 32
    client.spin_for(0.3)
    assert feedback[-1].candidates_done == feedback[-1].candidates_total == 6
    done = [f.candidates_done for f in feedback]
    assert done == sorted(done)
    before = client.call(_srv("GetStatus"), "/transfer_learner/get_status")

    grid = list(np.geomspace(1e-3, 10.0, 100))
    big, fb_big = client.goal(FitPriors, FIT, descriptor_file=data["big"], gammas=grid,
                              cs=grid[:50])
    client.spin_until(lambda: len(fb_big) >= 1, TIMEOUT_S, "the first grid feedback")
    other, _ = client.goal(FitPriors, FIT, descriptor_file=data["priors"])
    status, result = client.wait_result(other, TIMEOUT_S)
    assert status == _status().STATUS_ABORTED and "already in progress" in result.message
    client.cancel_goal(big, TIMEOUT_S)
    status, result = client.wait_result(big, TIMEOUT_S)
    assert status == _status().STATUS_CANCELED, result.message
    assert "previous priors are unchanged" in result.message
    after = client.call(_srv("GetStatus"), "/transfer_learner/get_status")
    assert list(after.priors) == list(before.priors)
    assert after.model_version == before.model_version and not after.training
