"""A trial streamed through the feature node gives the offline descriptor of the same frames."""

from __future__ import annotations

import array
import time

import numpy as np
import pytest

pytestmark = pytest.mark.ros


def _frame_msg(frame, stamp_ns):
    from tactile_common.layout import ELECTRODES, PAC, PDC, TAC, TDC

    from tactile_interfaces.msg import BiotacAll

    msg = BiotacAll()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 10**9)
    msg.header.frame_id = "rh_distal"
    for tactile, row in zip(msg.tactiles, frame, strict=True):
        tactile.pac = array.array("h", row[PAC].tobytes())
        tactile.pac0, tactile.pac1 = int(row[PAC][0]), int(row[PAC][1])
        tactile.pdc, tactile.tac, tactile.tdc = int(row[PDC]), int(row[TAC]), int(row[TDC])
        tactile.electrodes = array.array("h", row[ELECTRODES].tobytes())
    return msg


def _event(trial_id, phase, stamp_ns, fingers, label):
    from tactile_interfaces.msg import ExplorationTrial

    e = ExplorationTrial()
    e.header.stamp.sec, e.header.stamp.nanosec = divmod(stamp_ns, 10**9)
    e.trial_id, e.phase, e.object_name = trial_id, phase, label
    e.sliding_fingers = list(fingers)
    return e


def test_streamed_trial_equals_offline_descriptor(start_node, client):
    from biotac_driver_sim.objects import shipped_library
    from biotac_driver_sim.synthesis import generate_trial
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from tactile_common.layout import finger_index
    from tactile_common.qos import SENSOR_STREAM_QOS
    from texture_features.descriptors import compute_descriptor, descriptor_names

    from tactile_interfaces.msg import BiotacAll, ExplorationTrial, TextureDescriptor

    start_node("texture_features", "texture_features_node")
    events = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    frames_pub = client.node.create_publisher(BiotacAll, "/rh/tactile", SENSOR_STREAM_QOS)
    trial_pub = client.node.create_publisher(ExplorationTrial, "/exploration/trial", events)
    out = client.collect(TextureDescriptor, "/texture_features/descriptors")
    client.spin_until(lambda: frames_pub.get_subscription_count() >= 1
                      and trial_pub.get_subscription_count() >= 1, 30.0, "the feature node")
    client.spin_for(1.0)

    trial = generate_trial(shipped_library()["toothbrush"], np.random.default_rng(5))
    t0 = time.time_ns()
    step = 10_000_000
    trial_pub.publish(_event(7, ExplorationTrial.PHASE_START, t0, trial.sliding_fingers, "x"))
    client.spin_for(0.2)
    for k, frame in enumerate(trial.frames):
        frames_pub.publish(_frame_msg(frame, t0 + k * step))
        time.sleep(0.001)
    end = t0 + (trial.n_frames - 1) * step
    trial_pub.publish(_event(7, ExplorationTrial.PHASE_END, end, (), ""))
    for k in range(1, 20):  # a few resting frames after the end close the trial
        frames_pub.publish(_frame_msg(trial.frames[-1], end + k * step))
        time.sleep(0.001)
    client.spin_until(lambda: len(out) >= 1, 30.0, "the descriptor")

    msg = out[0]
    assert msg.trial_id == 7 and msg.label == "x"
    assert list(msg.fingers) == list(trial.sliding_fingers)
    assert list(msg.names) == list(descriptor_names())
    assert msg.missing_fraction == 0.0
    window = trial.frames[:, [finger_index(f) for f in trial.sliding_fingers], :]
    offline = compute_descriptor(window.astype(np.float64))
    np.testing.assert_allclose(msg.values, offline, rtol=0, atol=1e-9)
