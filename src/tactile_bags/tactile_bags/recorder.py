"""ROS 2 node recording the tactile graph's topics into a rosbag2 bag.

Subscribes raw (CDR bytes, no deserialisation) and stores each message under its receive
time on the node's clock (sim time with use_sim_time), as rosbag2 does. What is recorded is
flushed to the storage file every ``flush_period_s`` of wall time (sqlite3 commits, MCAP
chunks), so a kill (SIGKILL, a crash, power to the process cut) loses at most that last
moment. The bag is closed, with its metadata.yaml, on a clean shutdown (Ctrl-C / SIGTERM /
SIGINT); after a kill, ``bag_reindex BAG`` rebuilds metadata.yaml from the storage file.
"""

from __future__ import annotations

import sys
from collections.abc import Callable

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from tactile_common.node import declare_parameters, described, float_range, run_node

from tactile_bags.bags import (
    DEFAULT_FLUSH_PERIOD_S,
    GRAPH_TOPICS,
    STORAGES,
    BagError,
    BagRecorder,
)
from tactile_bags.ros_types import message_class, qos_for


class BagRecorderNode(Node):
    """Records the configured topics until shutdown."""

    def __init__(self) -> None:
        super().__init__("bag_recorder")
        p = declare_parameters(self, [
            ("path", "", described("Bag directory to create (must not exist).")),
            ("storage", "sqlite3", described("Storage plugin.", choices=STORAGES)),
            ("topics", list(GRAPH_TOPICS), described("Topics to record (of the graph's topics).")),
            ("flush_period_s", DEFAULT_FLUSH_PERIOD_S, float_range(
                0.05, 60.0, "Wall-clock seconds between flushes to the storage file: the most "
                "a kill of the recorder can cost.")),
        ])
        path = str(p["path"])
        if not path:
            raise BagError("parameter 'path' is required")
        names = [str(t) for t in p["topics"]]
        unknown = [t for t in names if t not in GRAPH_TOPICS]
        if unknown:
            raise BagError(f"cannot record unknown topics {unknown}; known: {list(GRAPH_TOPICS)}")
        topics = {t: GRAPH_TOPICS[t] for t in names}
        flush_period = float(p["flush_period_s"])
        self.recorder = BagRecorder(path, topics, str(p["storage"]),
                                    flush_period_s=flush_period)
        self._unclocked = 0
        for topic, spec in topics.items():
            self.create_subscription(
                message_class(spec.msgtype), topic, self._writer_for(topic), qos_for(spec),
                raw=True)
        # Wall time (steady), not the node's clock: with use_sim_time a stalled /clock must
        # not stop the flushes.
        self.create_timer(flush_period / 2, self.recorder.flush_if_due,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(
            f"recording {names} into {path} (flushed every {flush_period:g} s)")

    def _writer_for(self, topic: str) -> Callable[[bytes], None]:
        def _write(data: bytes) -> None:
            stamp = self.get_clock().now().nanoseconds
            if stamp <= 0:
                # use_sim_time before the first /clock: the clock reads 0, and filing the
                # message at time 0 would put a gap of the whole epoch into the bag.
                self._unclocked += 1
                return
            self.recorder.write(topic, stamp, data)

        return _write

    def close(self) -> None:
        """Finish the bag."""
        self.recorder.close()
        text = f"bag closed: {self.recorder.counts}"
        if self._unclocked:
            text += f"; {self._unclocked} message(s) before the first /clock not recorded"
        if self.context.ok():
            self.get_logger().info(text)
        else:  # after Ctrl-C the context is down and /rosout with it
            print(f"bag_recorder: {text}", file=sys.stderr)


def main(args: list[str] | None = None) -> None:
    # SIGTERM as Ctrl-C: the spin ends with the context still up, so close() can log.
    run_node(BagRecorderNode, "bag_recorder: ", (BagError,), args=args,
             on_exit=BagRecorderNode.close, sigterm_interrupts=True)
