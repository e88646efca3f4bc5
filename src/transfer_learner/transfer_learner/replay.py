"""Publish a recorded bag's messages with their original timing (or faster), with /clock.

The command-line twin of ``ros2 bag play --clock``: the stored CDR bytes are published as
they are, so the graph downstream computes from a bag what it computed live. Run
``bag_replay BAG [--rate R] [--topics T ...]``; nodes that should follow the bag's time
take ``use_sim_time:=true``.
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

from transfer_learner.bags import GRAPH_TOPICS, BagError, TopicSpec, bag_topics, read_bag
from transfer_learner.bags import replay_offsets as offsets_of
from transfer_learner.ros_types import message_class, qos_for


class BagReplayNode(Node):
    """Publishes one bag; `play` blocks until every message is out."""

    def __init__(self, bag: str, topics: Sequence[str] | None, rate: float, clock: bool) -> None:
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
        self._clock_pub = self.create_publisher(Clock, "/clock", 10) if clock else None

    def play(self, start_delay_s: float = 1.0) -> int:
        """Publish every message on schedule; returns how many were published."""
        messages = list(read_bag(self.bag, self.topics))
        due = offsets_of([m.stamp_ns for m in messages], self.rate)
        time.sleep(start_delay_s)  # let subscribers discover the publishers
        start = time.monotonic()
        for message, offset in zip(messages, due, strict=True):
            wait = start + offset - time.monotonic()
            if wait > 0:
                time.sleep(wait)
            if self._clock_pub is not None:
                stamp = Clock()
                stamp.clock.sec, stamp.clock.nanosec = divmod(message.stamp_ns, 1_000_000_000)
                self._clock_pub.publish(stamp)
            self._pubs[message.topic].publish(message.data)
        return len(messages)


def main(argv: Sequence[str] | None = None) -> None:
    argv = list(sys.argv[1:] if argv is None else argv)
    ros_args = rclpy.utilities.remove_ros_args(["bag_replay", *argv])[1:]
    parser = argparse.ArgumentParser(prog="bag_replay", description=__doc__)
    parser.add_argument("bag", help="rosbag2 bag directory")
    parser.add_argument("--rate", type=float, default=1.0, help="speed factor (default 1)")
    parser.add_argument("--topics", nargs="+", help="replay only these topics")
    parser.add_argument("--no-clock", action="store_true", help="do not publish /clock")
    parser.add_argument("--start-delay", type=float, default=1.0,
                        help="seconds to wait for subscribers before the first message")
    args = parser.parse_args(ros_args)
    if not args.rate > 0:
        parser.error("--rate must be positive")
    rclpy.init(args=["bag_replay", *argv])
    node = None
    try:
        node = BagReplayNode(args.bag, args.topics, args.rate, not args.no_clock)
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
