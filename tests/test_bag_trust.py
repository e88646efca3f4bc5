"""Bags as a user relies on them: a killed recorder loses only its last moment and is
repaired by bag_reindex; bag_replay refuses a bad bag in one line and publishes a bounded
/clock that never runs ahead of the bag."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest
from conftest import node_executable

pytestmark = pytest.mark.ros

T0 = 1_700_000_000 * 10**9


def _run(exe: str, *args: str, env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run([node_executable("tactile_bags", exe), *args], env=env,
                          capture_output=True, text=True, timeout=60)


def _frame_stamp(data: bytes) -> int:
    """Header stamp (ns) of a recorded BiotacAll, read from its CDR bytes."""
    from tactile_common.messages import biotac_all_from_cdr

    decoded = biotac_all_from_cdr(data)
    assert decoded is not None, "a recorded /rh/tactile message is not a BiotacAll"
    return decoded[0]


def _one_line_refusal(proc: subprocess.CompletedProcess[str], prog: str) -> str:
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert proc.returncode == 1, (proc.returncode, proc.stderr)
    assert "Traceback" not in proc.stderr, proc.stderr
    assert len(lines) == 1 and lines[0].startswith(f"{prog}: "), proc.stderr
    return lines[0]


def _frames_bag(path: Path, seconds: float, storage: str = "sqlite3") -> int:
    """A bag of `seconds` of 100 Hz BiotacAll messages from T0; returns the last stamp."""
    from rclpy.serialization import serialize_message
    from tactile_bags.bags import GRAPH_TOPICS, BagRecorder

    from tactile_interfaces.msg import BiotacAll

    data = serialize_message(BiotacAll())
    n = round(seconds * 100)
    with BagRecorder(path, {"/rh/tactile": GRAPH_TOPICS["/rh/tactile"]}, storage) as rec:
        for i in range(n):
            rec.write("/rh/tactile", T0 + i * 10**7, data)
    return T0 + (n - 1) * 10**7


def test_a_killed_recorder_keeps_all_but_its_last_second_in_both_storages(
        start_node, client, ros_env, tmp_path):
    from rclpy.qos import qos_profile_sensor_data
    from tactile_bags.bags import read_bag

    from tactile_interfaces.msg import BiotacAll

    bags = {s: tmp_path / f"{s}.bag" for s in ("sqlite3", "mcap")}
    recorders = {s: start_node("tactile_bags", "bag_recorder", "-p", f"path:={bag}",
                               "-p", f"storage:={s}", "-p", "topics:=['/rh/tactile']")
                 for s, bag in bags.items()}
    start_node("biotac_driver_sim", "biotac_sim_node")
    frames = client.collect(BiotacAll, "/rh/tactile", qos_profile_sensor_data)
    client.wait_for_subscribers("/rh/tactile", 3)
    client.spin_until(lambda: len(frames) >= 10, 30.0, "the tactile stream")
    client.spin_for(5.0)
    for proc in recorders.values():
        proc.kill()  # SIGKILL: no handler runs, the bag is never closed
    # What the stream held at the kill, by the stamps this test's own subscriber received:
    # measured against the stream rather than the wall clock, a simulator or recorder slowed
    # by a busy machine is not read as a recorder that lost data.
    seen = sorted(m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in frames)
    for proc in recorders.values():
        proc.wait(timeout=10)
    for storage, bag in bags.items():
        assert not (bag / "metadata.yaml").exists()
        if storage == "sqlite3":  # the refusal does not depend on the storage
            refusal = _one_line_refusal(_run("bag_replay", str(bag), env=ros_env),
                                        "bag_replay")
            assert "bag_reindex" in refusal
        repaired = _run("bag_reindex", str(bag), env=ros_env)
        assert repaired.returncode == 0, repaired.stderr
        stamps = [m.stamp_ns for m in read_bag(bag)]
        assert stamps, f"{storage}: nothing kept"
        header = sorted(_frame_stamp(m.data) for m in read_bag(bag))
        lost_s = (seen[-1] - header[-1]) / 1e9
        # From the bag's first frame (a recorder whose subscription matched the simulator
        # later than this test's did never saw the frames before) to 1.5 s before the kill.
        window = (max(seen[0], header[0]), seen[-1] - 15 * 10**8)
        expected = sum(1 for s in seen if window[0] <= s <= window[1])
        kept = sum(1 for s in header if window[0] <= s <= window[1])
        print(f"{storage}: kept {len(stamps)} frames; of the {expected} frames this test "
              f"received from its first frame to 1.5 s before the kill the bag holds {kept}; "
              f"the last {lost_s:.2f} s of the stream before the kill lost")
        assert lost_s < 1.5, f"{storage}: {lost_s:.2f} s before the kill lost"
        # The recorder's subscription is best effort (sensor QoS) like this test's: on a busy
        # machine each drops some frames on reception, which is not what a kill costs.
        assert expected > 100 and kept >= 0.75 * expected, (storage, kept, expected)


def test_bag_replay_refuses_a_bad_bag_in_one_line(ros_env, tmp_path):
    assert "does not exist" in _one_line_refusal(
        _run("bag_replay", str(tmp_path / "absent"), env=ros_env), "bag_replay")
    (tmp_path / "empty").mkdir()
    assert "not a rosbag2 bag" in _one_line_refusal(
        _run("bag_replay", str(tmp_path / "empty"), env=ros_env), "bag_replay")
    unindexed = tmp_path / "unindexed"
    unindexed.mkdir()
    (unindexed / "unindexed.db3").write_bytes(b"")
    assert "bag_reindex" in _one_line_refusal(
        _run("bag_replay", str(unindexed), env=ros_env), "bag_replay")
    cut = tmp_path / "cut.bag"  # metadata.yaml present, the MCAP file lost its end
    _frames_bag(cut, 0.5, "mcap")
    mcap = cut / "cut.bag.mcap"
    mcap.write_bytes(mcap.read_bytes()[:-100])
    assert "bag_reindex --force" in _one_line_refusal(
        _run("bag_replay", str(cut), env=ros_env), "bag_replay")


def test_replay_clock_is_bounded_and_never_ahead_of_the_bag(start_node, client, tmp_path):
    from rosgraph_msgs.msg import Clock

    bag = tmp_path / "frames.bag"
    last = _frames_bag(bag, 4.0)  # 400 messages: one /clock each would be 400
    clocks = client.collect(Clock, "/clock")
    for hz, most in (("40", 2.0 * 40 + 5), ("10", 2.0 * 10 + 5)):
        clocks.clear()
        replay = start_node("tactile_bags", "bag_replay",
                            cli=(str(bag), "--rate", "2", "--clock", hz, "--start-delay", "2"))
        client.spin_until(lambda r=replay: r.poll() is not None, 60.0, "the replay to finish")
        client.spin_for(0.5)
        assert replay.returncode == 0
        stamps = [c.clock.sec * 10**9 + c.clock.nanosec for c in clocks]
        print(f"--clock {hz}: {len(stamps)} /clock messages for 400 messages over 2 s")
        assert stamps == sorted(stamps) and stamps[0] >= T0 and stamps[-1] == last
        assert 0.4 * most < len(stamps) <= most, (hz, len(stamps))
