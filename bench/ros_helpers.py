"""Trivial ROS 2 nodes the ROS benchmarks use as floors, run as their own processes.

``python -m bench.ros_helpers trigger``: a std_srvs/Trigger service (``/bench/trigger``)
on the learner node's executor (MultiThreadedExecutor, 4 threads), answering at once: the
floor of a service round trip, and its RSS the floor of a node's memory. ``sink``:
subscribes a BiotacAll topic with the stream's sensor QoS and does nothing: the floor of
any node that reads the stream in Python. ``pub``: publishes a full-size BiotacAll from a
100 Hz timer: the floor of the simulator's publishing (rate, jitter, CPU).
"""

from __future__ import annotations

import argparse
import array
import time
from collections.abc import Sequence
from typing import Any

import rclpy
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from tactile_common.node import run_node
from tactile_common.qos import SENSOR_STREAM_QOS

TRIGGER_SERVICE = "/bench/trigger"


def _trigger() -> Node:
    from std_srvs.srv import Trigger

    node = rclpy.create_node("bench_trigger")

    def serve(_req: Any, res: Any) -> Any:
        res.success, res.message = True, "ok"
        return res

    node.create_service(Trigger, TRIGGER_SERVICE, serve)
    return node


def _sink(topic: str) -> Node:
    from tactile_interfaces.msg import BiotacAll

    node = rclpy.create_node("bench_sink")
    node.create_subscription(BiotacAll, topic, lambda _msg: None, SENSOR_STREAM_QOS)
    return node


def _pub(topic: str, rate_hz: float) -> Node:
    from tactile_interfaces.msg import BiotacAll

    node = rclpy.create_node("bench_pub")
    pub = node.create_publisher(BiotacAll, topic, SENSOR_STREAM_QOS)
    t0, epoch, sent = time.monotonic(), time.time_ns(), [0]

    def tick() -> None:
        while sent[0] < int((time.monotonic() - t0) * rate_hz):
            msg = BiotacAll()
            stamp = epoch + round(sent[0] * 1e9 / rate_hz)
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
            msg.header.frame_id = "rh_distal"
            for tactile in msg.tactiles:
                tactile.pac = array.array("h", bytes(44))
                tactile.electrodes = array.array("h", bytes(38))
            pub.publish(msg)
            sent[0] += 1

    node.create_timer(1.0 / rate_hz, tick)
    return node


def main(argv: Sequence[str] | None = None) -> int:
    """Run one helper node until SIGINT."""
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("mode", choices=("trigger", "sink", "pub"))
    parser.add_argument("--topic", default="/bench/tactile")
    parser.add_argument("--rate", type=float, default=100.0)
    args = parser.parse_args(argv)
    run_node({"trigger": _trigger, "sink": lambda: _sink(args.topic),
              "pub": lambda: _pub(args.topic, args.rate)}[args.mode], "bench helper: ",
             executor=(lambda: MultiThreadedExecutor(num_threads=4))
             if args.mode == "trigger" else None)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
