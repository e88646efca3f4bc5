"""Publish a recorded bag's messages with their original timing (or faster), with /clock.

The command-line twin of ``ros2 bag play --clock``: the stored CDR bytes are published as
they are, so the graph downstream computes from a bag what it computed live. Run
``bag_replay BAG [--rate R] [--topics T ...] [--clock HZ | --no-clock]``; nodes that should
follow the bag's time take ``use_sim_time:=true``. /clock is published at a bounded rate
(40 Hz by default, as rosbag2's player), never ahead of the messages already published.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence

import rclpy
import rclpy.utilities
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from tactile_common.topics import CLOCK

from tactile_bags.bags import (
    DEFAULT_CLOCK_HZ,
    GRAPH_TOPICS,
    MAX_CLOCK_HZ,
    BagError,
    ClockPacer,
    TopicSpec,
    bag_topics,
    read_bag,
)
from tactile_bags.bags import replay_offsets as offsets_of
from tactile_bags.ros_types import message_class, qos_for


class BagReplayNode(Node):
    """Publishes one bag; `play` blocks until every message is out."""

    def __init__(
        self, bag: str, topics: Sequence[str] | None, rate: float, clock_hz: float | None
    ) -> None:
        super().__init__("bag_replay")
        self.bag = bag
        self.rate = rate
        available = bag_topics(bag)
        chosen = list(topics) if topics else list(available)
        missing = [t for t in chosen if t not in available]
        if missing:
            raise BagError(f"bag {bag} has no topic(s) {missing}; it has {sorted(available)}")
        self.topics = chosen
        self._pubs = {
            t: self.create_publisher(
                message_class(available[t]), t,
                qos_for(GRAPH_TOPICS.get(t, TopicSpec(available[t], sensor=False))))
            for t in chosen
        }
        self._clock_pacer: ClockPacer | None = None
        if clock_hz is not None:
            clock_pub = self.create_publisher(Clock, CLOCK, 10)

            def _publish_clock(stamp_ns: int) -> None:
                msg = Clock()
                msg.clock.sec, msg.clock.nanosec = divmod(stamp_ns, 1_000_000_000)
                clock_pub.publish(msg)

            self._clock_pacer = ClockPacer(_publish_clock, clock_hz)

    def play(self, start_delay_s: float = 1.0) -> int:
        """Publish every message on schedule; returns how many were published."""
        messages = list(read_bag(self.bag, self.topics))
        due = offsets_of([m.stamp_ns for m in messages], self.rate)
        time.sleep(start_delay_s)  # let subscribers discover the publishers
        start = time.monotonic()
        clock = self._clock_pacer
        t0 = messages[0].stamp_ns if messages else 0
        if clock is not None and messages:
            clock.publish(t0)  # sim-time nodes (a recorder) have a time for the first message
        for message, offset in zip(messages, due, strict=True):
            while (wait := start + offset - (now := time.monotonic())) > 0:
                if clock is None:
                    time.sleep(wait)
                    break
                # Bag time so far: before this message's stamp, after every one published.
                played = t0 + int((now - start) * self.rate * 1e9)
                clock.offer(now, min(played, message.stamp_ns - 1))
                time.sleep(max(0.0, min(wait, clock.next_due_s - time.monotonic())))
            self._pubs[message.topic].publish(message.data)
            if clock is not None:
                clock.offer(time.monotonic(), message.stamp_ns)
        if clock is not None and messages:
            clock.publish(messages[-1].stamp_ns)  # the bag's end, whatever the rate
        return len(messages)


def main(argv: Sequence[str] | None = None) -> None:
    argv = list(sys.argv[1:] if argv is None else argv)
    ros_args = rclpy.utilities.remove_ros_args(["bag_replay", *argv])[1:]
    parser = argparse.ArgumentParser(prog="bag_replay", description=__doc__)
    parser.add_argument("bag", help="rosbag2 bag directory")
    parser.add_argument("--rate", type=float, default=1.0, help="speed factor (default 1)")
    parser.add_argument("--topics", nargs="+", help="replay only these topics")
    parser.add_argument("--clock", type=float, nargs="?", const=DEFAULT_CLOCK_HZ,
                        default=DEFAULT_CLOCK_HZ, metavar="HZ",
                        help=f"publish /clock at HZ (default {DEFAULT_CLOCK_HZ:g}, as rosbag2's "
                             "player; the bag time of the messages sent so far)")
    parser.add_argument("--no-clock", action="store_true", help="do not publish /clock")
    parser.add_argument("--start-delay", type=float, default=1.0,
                        help="seconds to wait for subscribers before the first message")
    args = parser.parse_args(ros_args)
    if not args.rate > 0:
        parser.error("--rate must be positive")
    if not 0 < args.clock <= MAX_CLOCK_HZ:
        parser.error(f"--clock must be in (0, {MAX_CLOCK_HZ:g}] Hz")
    rclpy.init(args=["bag_replay", *argv])
    node = None
    try:
        node = BagReplayNode(args.bag, args.topics, args.rate,
                             None if args.no_clock else args.clock)
        count = node.play(args.start_delay)
        node.get_logger().info(f"replayed {count} messages from {args.bag}")
    except BagError as exc:
        print(f"bag_replay: {exc}", file=sys.stderr)
        raise SystemExit(1) from None
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
