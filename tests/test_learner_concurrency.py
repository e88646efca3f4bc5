"""Training in progress never blocks get_status; concurrent requests are served."""

from __future__ import annotations

import time

import numpy as np
import pytest

pytestmark = pytest.mark.ros


def test_get_status_answers_while_priors_train(start_node, rclpy_context, tmp_path):
    from ros_client import RosClient
    from texture_features.table import DescriptorTable

    from tactile_interfaces.srv import GetStatus, TrainPriors

    rng = np.random.default_rng(0)
    n, d, k = 900, 30, 10
    labels = tuple(f"texture {i % k}" for i in range(n))
    centres = rng.normal(0, 2, (k, d))
    X = centres[[i % k for i in range(n)]] + rng.normal(0, 1, (n, d))
    names = tuple(f"f{i}" for i in range(d))
    table = DescriptorTable.from_rows(X, names, labels, "test", fingers="ff")
    path = table.save(tmp_path / "big.npz")
    start_node("transfer_learner", "transfer_learner_node")
    client = RosClient(rclpy_context)
    try:
        client.call_retrying(GetStatus, "/transfer_learner/get_status")
        train = client.node.create_client(TrainPriors, "/transfer_learner/train_priors")
        assert train.wait_for_service(timeout_sec=30)
        future = train.call_async(TrainPriors.Request(descriptor_file=str(path)))
        seen_training = False
        latencies = []
        while not future.done():
            t0 = time.monotonic()
            status = client.call(GetStatus, "/transfer_learner/get_status", timeout_s=30)
            latencies.append(time.monotonic() - t0)
            seen_training |= status.training
            client.executor.spin_once(timeout_sec=0.05)
        client.executor.spin_until_future_complete(future, timeout_sec=60)
        assert future.result().success, future.result().message
        assert seen_training, "training finished before get_status could observe it"
        assert max(latencies) < 2.0
        second = client.call(TrainPriors, "/transfer_learner/train_priors",
                             descriptor_file=str(path))
        assert second.success
        assert client.call(GetStatus, "/transfer_learner/get_status").phase == "priors_trained"
    finally:
        client.close()
