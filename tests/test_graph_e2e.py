"""The whole graph as separate processes: simulator → features → learner, bags, replay."""

from __future__ import annotations

import shutil
import signal
import sqlite3
import time

import numpy as np
import pytest

pytestmark = [pytest.mark.ros, pytest.mark.slow]

PRIORS = ["red ball", "rough ball", "apple", "string ball"]
NEW = ["spray", "toothbrush", "paper box", "soap"]
SIM = ("-p", "time_scale:=4.0", "-p", "sliding_duration_s:=1.5", "-p", "rest_s:=0.3")
SIM_TIME = ("-p", "use_sim_time:=true")
"""Only the bag recorder takes sim time (the bag holds the simulated timeline): the feature
node windows trials by header stamps and the learner reads no clock."""


def _stop(proc):
    proc.send_signal(signal.SIGINT)
    proc.wait(timeout=20)


def test_client_in_another_process_gets_tactile_frames_and_learner_answers(start_node, client):
    from rclpy.qos import qos_profile_sensor_data

    from tactile_interfaces.msg import BiotacAll
    from tactile_interfaces.srv import GetStatus

    start_node("biotac_driver_sim", "biotac_sim_node")
    start_node("transfer_learner", "transfer_learner_node")
    frames = client.collect(BiotacAll, "/rh/tactile", qos_profile_sensor_data)
    client.spin_until(lambda: len(frames) >= 5, 30.0, "BiotacAll frames")
    msg = frames[-1]
    assert msg.header.frame_id == "rh_distal"
    assert len(msg.tactiles) == 5
    assert all(len(t.electrodes) == 19 and len(t.pac) == 22 for t in msg.tactiles)
    status = client.call_retrying(GetStatus, "/transfer_learner/get_status")
    assert status.success and status.phase == "collecting_priors"


def test_simulator_streams_at_100_hz_with_24_joints(start_node, client):
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import JointState

    from tactile_interfaces.msg import BiotacAll

    start_node("biotac_driver_sim", "biotac_sim_node", "-p", "explore_objects:=['apple']",
               "-p", "trials_per_object:=3")
    arrivals: list[tuple[float, int]] = []

    def arrived(msg: BiotacAll) -> None:
        arrivals.append((time.monotonic(), msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec))

    client.node.create_subscription(BiotacAll, "/rh/tactile", arrived, qos_profile_sensor_data)
    joints = client.collect(JointState, "/joint_states", qos_profile_sensor_data)
    client.spin_until(lambda: len(arrivals) > 50, 30.0, "the stream to start")
    client.spin_for(1.0)
    n0 = len(arrivals)
    client.spin_for(10.0)
    recv = np.array([r for r, _ in arrivals[n0:]])
    stamps = np.array([s for _, s in arrivals[n0:]], dtype=np.int64)
    # Header stamps advance by exactly 10 ms of simulated time per frame, so the stamps
    # give what the simulator published, whatever this client dropped (best effort).
    steps = np.diff(stamps)
    assert np.all(steps % 10_000_000 == 0) and np.all(steps > 0)
    # The rate is how fast simulated time advances against the wall clock. Each end of
    # the window is the median lag (receipt minus stamp) over two seconds: a stall of
    # either process for a moment at an edge (the node catches up after one) moves a
    # few receipts, not the median.
    lag = recv - (stamps - stamps[0]) * 1e-9
    head, tail = recv < recv[0] + 2.0, recv > recv[-1] - 2.0
    span = float(np.median(recv[tail]) - np.median(recv[head]))
    drift = float(np.median(lag[tail]) - np.median(lag[head]))
    rate = 100.0 * (1.0 - drift / span)
    assert 98.0 <= rate <= 102.0, f"/rh/tactile published at {rate:.1f} Hz"
    published = (stamps[-1] - stamps[0]) // 10_000_000 + 1
    assert len(stamps) >= 0.9 * published, f"received {len(stamps)} of {published} frames"
    assert len(joints[-1].name) == 24
    assert joints[-1].name[0] == "rh_FFJ1" and len(joints[-1].position) == 24


def _explore(client, obj, n, label):
    res = client.explore(obj, n, label)
    assert res.success, res.message
    return list(res.trial_ids)


def _warm_up(client, descriptors):
    """Explore one unlabelled trial until its descriptor arrives: the simulator, feature
    node and recorder have then matched (an event published before that is lost)."""
    for topic, count in (("/rh/tactile", 2), ("/exploration/trial", 2),
                         ("/texture_features/descriptors", 3)):
        client.wait_for_subscribers(topic, count)
    for _ in range(5):
        trial = _explore(client, PRIORS[0], 1, False)[0]
        try:
            client.spin_until(lambda t=trial: t in {d.trial_id for d in descriptors}, 15.0,
                              "warm-up")
        except TimeoutError:
            continue
        client.spin_for(2.0)  # the recorder discovers the simulator on its own schedule
        return
    raise TimeoutError("no descriptor for five warm-up trials")


def test_graph_learns_recognises_and_a_replayed_bag_reproduces_it(start_node, client, tmp_path):
    from tactile_interfaces.msg import TextureDescriptor, TextureRecognition
    from tactile_interfaces.srv import GetStatus, ResetTask, SaveModels, TrainPriors

    bag = tmp_path / "run.bag"
    models = tmp_path / "models"
    sim = start_node("biotac_driver_sim", "biotac_sim_node", *SIM)
    features = start_node("texture_features", "texture_features_node")
    learner = start_node("transfer_learner", "transfer_learner_node")
    recorder = start_node("tactile_bags", "bag_recorder", *SIM_TIME, "-p", f"path:={bag}")
    descriptors = client.collect(TextureDescriptor, "/texture_features/descriptors")
    recognitions = client.collect(TextureRecognition, "/transfer_learner/recognition")
    client.call_retrying(GetStatus, "/transfer_learner/get_status")
    _warm_up(client, descriptors)
    ids = [i for obj in PRIORS for i in _explore(client, obj, 6, True)]
    client.spin_until(lambda: {d.trial_id for d in descriptors} >= set(ids), 120.0,
                      "prior descriptors")
    client.spin_until(
        lambda: client.call(GetStatus, "/transfer_learner/get_status").n_prior_samples
        == len(ids), 20.0, "prior samples")
    trained = client.call(TrainPriors, "/transfer_learner/train_priors")
    assert trained.success, trained.message
    assert client.call(ResetTask, "/transfer_learner/reset_task", method="hybrid").success
    train_ids = [i for obj in NEW for i in _explore(client, obj, 4, True)]
    test_ids = {obj: _explore(client, obj, 4, False) for obj in NEW}
    wanted = set(train_ids) | {i for v in test_ids.values() for i in v}
    expected = wanted - {train_ids[0]}  # the very first sample has no class to compare with
    client.spin_until(lambda: {r.trial_id for r in recognitions} >= expected, 240.0,
                      "recognitions", fail=False)
    missing = sorted(expected - {r.trial_id for r in recognitions})
    no_descriptor = sorted(set(missing) - {d.trial_id for d in descriptors})
    assert not missing, (f"no recognition within 240 s for trials {missing} "
                         f"(of which without a descriptor: {no_descriptor})")
    client.spin_for(1.0)
    status = client.call(GetStatus, "/transfer_learner/get_status")
    assert sorted(status.classes) == sorted(NEW)
    live = {r.trial_id: r for r in recognitions}
    truth = {i: obj for obj, v in test_ids.items() for i in v}
    accuracy = np.mean([live[i].label == obj for i, obj in truth.items()])
    assert accuracy >= 0.6, f"accuracy {accuracy:.2f} with chance {1 / len(NEW):.2f}"
    assert all(live[i].true_label == "" for i in truth)
    assert client.call(SaveModels, "/transfer_learner/save_models", directory=str(models)).success
    _stop(recorder)
    _stop(sim)  # its live frames would make the replayed ones look stale
    _stop(features)
    _stop(learner)

    # A fresh feature node and learner (loaded with the saved model, not learning from the
    # topic) fed by the bag must reproduce every recognition of the test trials.
    replay_models = tmp_path / "replay_models"
    shutil.copytree(models, replay_models)
    recognitions.clear()
    start_node("texture_features", "texture_features_node")
    start_node("transfer_learner", "transfer_learner_node",
               "-p", f"model_dir:={replay_models}", "-p", "topic_learning:=none")
    client.forget_services()
    client.call_retrying(GetStatus, "/transfer_learner/get_status")
    n_live = len(descriptors)
    replay = start_node("tactile_bags", "bag_replay",
                        cli=(str(bag), "--rate", "4", "--topics", "/rh/tactile",
                             "/exploration/trial"))
    client.spin_until(lambda: replay.poll() is not None, 240.0, "the replay to finish")
    assert replay.returncode == 0
    client.spin_until(lambda: {r.trial_id for r in recognitions} >= set(truth), 10.0,
                      "the last replayed recognitions", fail=False)
    again = {r.trial_id: r for r in recognitions}
    # Frames travel best effort (sensor-data QoS): under load a frame can be lost live or on
    # replay (the assembler counts every lost frame), and then that trial's descriptor
    # legitimately differs. Every trial complete in both runs must be reproduced exactly (at
    # least three of them, so the check is not vacuous), and nearly all recognitions agree.
    live_desc = {d.trial_id: d for d in descriptors[:n_live]}
    replay_desc = {d.trial_id: d for d in descriptors[n_live:]}
    present = [i for i in truth if i in again and i in replay_desc]
    assert len(present) >= 0.75 * len(truth), f"only {len(present)} test trials replayed"
    complete = [i for i in present
                if live_desc[i].missing_fraction == 0 == replay_desc[i].missing_fraction]
    lossy_live = sum(live_desc[i].missing_fraction > 0 for i in present)
    lossy_replay = sum(replay_desc[i].missing_fraction > 0 for i in present)
    report = (f"{len(present)} of {len(truth)} test trials replayed, {len(complete)} complete "
              f"(frames lost live in {lossy_live}, on replay in {lossy_replay})")
    print(report)
    assert len(complete) >= 3, report
    for i in complete:
        assert np.array_equal(replay_desc[i].values, live_desc[i].values), f"trial {i}"
        assert again[i].label == live[i].label
        assert np.allclose(again[i].scores, live[i].scores, rtol=0, atol=1e-9)
    agree = np.mean([again[i].label == live[i].label for i in present])
    assert agree >= 0.9, f"replay agrees on {agree:.0%} of the labels"

    # The offline reader on the recorded bag gives the live node's descriptors (1e-9).
    from texture_features.assembler import AssemblerConfig
    from texture_features.bag_source import read_bag_trials

    offline, _ = read_bag_trials(bag, assembler_config=AssemblerConfig(grace_s=0.01))
    by_id = {t.trial_id: t for t in offline}
    for i in complete:
        assert np.allclose(by_id[i].descriptor(), live_desc[i].values, rtol=0, atol=1e-9)


def test_bag_opens_with_independent_readers(start_node, client, tmp_path):
    """sqlite3 + rclpy's own CDR decoder, and the mcap + mcap-ros2-support readers."""
    from rclpy.serialization import deserialize_message

    from tactile_interfaces.msg import BiotacAll, ExplorationTrial

    topics = "topics:=['/rh/tactile', '/exploration/trial']"
    sq = start_node("tactile_bags", "bag_recorder", "-p", f"path:={tmp_path / 'a.bag'}",
                    "-p", topics)
    mc = start_node("tactile_bags", "bag_recorder", "-p", f"path:={tmp_path / 'b.bag'}",
                    "-p", "storage:=mcap", "-p", topics)
    events = client.collect(ExplorationTrial, "/exploration/trial")
    start_node("biotac_driver_sim", "biotac_sim_node", "-p", "sliding_duration_s:=1.0",
               "-p", "rest_s:=0.2")
    client.wait_for_subscribers("/exploration/trial", 3)
    for _ in range(5):  # warm up until the simulator's events reach this client
        client.explore("spray", 1, True)
        try:
            client.spin_until(lambda: len(events) >= 2, 10.0, "a warm-up trial")
            break
        except TimeoutError:
            continue
    client.spin_for(2.0)
    ids = set(_explore(client, "spray", 3, True))
    client.spin_until(lambda: len([e for e in events if e.trial_id in ids]) >= 6, 60.0,
                      "three trials")
    client.spin_for(0.5)
    _stop(sq)
    _stop(mc)

    db = next((tmp_path / "a.bag").glob("*.db3"))
    with sqlite3.connect(db) as con:
        rows = con.execute(
            "SELECT topics.name, topics.type, messages.data FROM messages "
            "JOIN topics ON messages.topic_id = topics.id ORDER BY messages.timestamp").fetchall()
        meta = con.execute("SELECT name, offered_qos_profiles FROM topics").fetchall()
    assert {r[0] for r in rows} == {"/rh/tactile", "/exploration/trial"}
    assert all("reliability" in q for _, q in meta)
    def keys(trials):
        return [(e.trial_id, e.phase, e.object_name, list(e.sliding_fingers))
                for e in trials if e.trial_id in ids]

    key = keys(events)
    stored = [deserialize_message(r[2], ExplorationTrial) for r in rows
              if r[0] == "/exploration/trial"]
    assert keys(stored) == key
    frames = [deserialize_message(r[2], BiotacAll) for r in rows if r[0] == "/rh/tactile"]
    assert len(frames) > 100 and all(len(f.tactiles[0].pac) == 22 for f in frames)

    from mcap_ros2.reader import read_ros2_messages

    mcap_file = next((tmp_path / "b.bag").glob("*.mcap"))
    decoded = list(read_ros2_messages(str(mcap_file)))
    trials = [m.ros_msg for m in decoded if m.channel.topic == "/exploration/trial"]
    assert keys(trials) == key
    tactile = [m.ros_msg for m in decoded if m.channel.topic == "/rh/tactile"]
    by_stamp = {(f.header.stamp.sec, f.header.stamp.nanosec): f for f in frames}
    matched = 0
    for m in tactile:
        f = by_stamp.get((m.header.stamp.sec, m.header.stamp.nanosec))
        if f is not None:
            matched += 1
            assert list(m.tactiles[2].electrodes) == list(f.tactiles[2].electrodes)
            assert list(m.tactiles[4].pac) == list(f.tactiles[4].pac)
    assert matched > 100
