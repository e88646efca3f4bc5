"""ROS 2 node of the simulated Shadow Hand: streams what the real drivers stream.

Publishes ``/<hand>/tactile`` (BiotacAll, 100 Hz of simulated time, sensor-data QoS, frame
``<hand>_distal``), ``/joint_states`` and ``/exploration/trial`` from the library's
ExplorationScheduler, serves ``~/explore`` and the ``~/explore_object`` action
(:mod:`biotac_driver_sim.explore_action`; it spins on a multi-threaded executor, since an
action goal waits for the frame timer's end events). With ``time_scale`` ≠ 1 it runs faster
(or slower) than real time and publishes ``/clock`` (the rule is
``tactile_common.sim_time.publishes_clock``) for ``use_sim_time`` consumers at
``clock_rate_hz`` per wall second (40 by default, as rosbag2's player does with
``--clock``), not once per frame: every sim-time node handles each /clock message. The
node's timers run on the steady clock (it is the clock source, sim time would be circular),
waking once per frame up to time_scale 1 and 50 times a wall second above it.
The node only converts ticks to messages; all behaviour lives in the library.
"""

from __future__ import annotations

import array
import time
from typing import Any

import rclpy.time
from builtin_interfaces.msg import Time
from rclpy.clock import Clock as RclpyClock
from rclpy.clock import ClockType
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from tactile_common.layout import FRAME_RATE_HZ, joint_names
from tactile_common.messages import biotac_all_to_cdr
from tactile_common.node import declare_parameters, described, float_range, int_range, run_node
from tactile_common.qos import EVENT_QOS, SENSOR_STREAM_QOS
from tactile_common.sim_time import publishes_clock

from biotac_driver_sim.config import SynthesisConfig
from biotac_driver_sim.errors import SimulatorError
from biotac_driver_sim.explore_action import ExploreObjectServer
from biotac_driver_sim.goals import MAX_ACTIVE_GOALS, ExploreGoals
from biotac_driver_sim.objects import load_library
from biotac_driver_sim.stream import ExplorationScheduler, Tick
from tactile_common import topics
from tactile_interfaces.msg import BiotacAll, ExplorationTrial
from tactile_interfaces.srv import Explore

MAX_BURST = 50
"""Most ticks published in one timer callback when catching up after a stall."""
FAST_WAKE_PERIOD_S = 0.02
"""Period of the frame timer above time_scale 1 (unless /clock asks for more): each wake
publishes the frames due (8 at time_scale 4; the sensor QoS queue holds such bursts), so
the executor's cost per wake-up, about a millisecond in rclpy, does not grow with the
speed-up. At time_scale ≤ 1 the timer wakes once per frame."""


class BiotacSimNode(Node):
    """Simulated hand; explorations are queued by parameters or the explore service."""

    def __init__(self) -> None:
        super().__init__("biotac_sim")
        p = self._declare()
        library = load_library(p["objects_file"] or None)
        config = SynthesisConfig(
            sliding_duration_s=p["sliding_duration_s"], noise_scale=p["noise_scale"],
            drift_scale=p["drift_scale"], hand_seed=p["hand_seed"])
        self._scheduler = ExplorationScheduler(library, config, seed=p["seed"], rest_s=p["rest_s"])
        for name in p["explore_objects"]:
            self._scheduler.request(name, p["trials_per_object"], p["publish_labels"])
        prefix = p["hand_prefix"]
        self._frame_id = f"{prefix}_distal"
        self._joint_names = list(joint_names(prefix))
        self._scale = p["time_scale"]
        self._goals = ExploreGoals(self._scheduler, self._scale)
        self._tactile_pub = self.create_publisher(
            BiotacAll, f"/{prefix}/tactile", SENSOR_STREAM_QOS)
        self._joint_pub = self.create_publisher(JointState, topics.JOINT_STATES, SENSOR_STREAM_QOS)
        self._trial_pub = self.create_publisher(
            ExplorationTrial, topics.TRIAL, EVENT_QOS)
        self._clock_pub = (self.create_publisher(Clock, topics.CLOCK, 10)
                           if publishes_clock(self._scale) else None)
        # One /clock per frame when the rate asks for at least that many (the old behaviour).
        self._clock_every_frame = p["clock_rate_hz"] >= FRAME_RATE_HZ * self._scale
        self._last_stamp: Time | None = None
        self.create_service(Explore, "~/explore", self._explore)
        self._explore_object = ExploreObjectServer(self, self._goals)
        self._t0_wall = time.monotonic()
        self._epoch_ns = time.time_ns()
        self._published = 0
        # Built once and refilled per tick: publish() serialises before it returns.
        self._joint_msg = JointState()
        self._joint_msg.name = self._joint_names
        self._clock_period_s = 1.0 / p["clock_rate_hz"]
        self._next_clock = time.monotonic()
        wake = 1.0 / (FRAME_RATE_HZ * self._scale)
        if self._scale > 1.0:
            wake = max(wake, min(FAST_WAKE_PERIOD_S, self._clock_period_s))
        self.create_timer(wake, self._on_timer,
                          clock=RclpyClock(clock_type=ClockType.STEADY_TIME))
        clock = (f", /clock at {p['clock_rate_hz']:g} Hz" if self._clock_pub is not None
                 and not self._clock_every_frame else
                 ", /clock every frame" if self._clock_pub is not None else "")
        self.get_logger().info(f"{len(library)} objects, time_scale {self._scale}{clock}, "
                               f"publishing /{prefix}/tactile")

    def _declare(self) -> dict[str, Any]:
        values = declare_parameters(self, [
            ("objects_file", "", described(
                "Object library YAML; empty uses the shipped 22 objects.")),
            ("seed", 0, int_range(0, 2**31 - 1, "Seed of the exploration stream.")),
            ("hand_seed", 0, int_range(0, 2**31 - 1, "Seed of the physical BioTac set.")),
            ("sliding_duration_s", 3.0, float_range(0.5, 30.0, "Sliding time per trial.")),
            ("rest_s", 1.0, float_range(0.05, 60.0, "Fingers lifted before each trial.")),
            ("time_scale", 1.0, float_range(
                0.1, 100.0, "Simulated seconds per wall second; ≠ 1 publishes /clock.")),
            ("clock_rate_hz", 40.0, float_range(
                1.0, 10000.0, "/clock messages per wall second at time_scale ≠ 1 (sim time "
                "then advances in steps of time_scale / clock_rate_hz s); at or above "
                "100 x time_scale, one per frame.")),
            ("noise_scale", 1.0, float_range(0.0, 10.0, "Sensor noise, 1 = nominal.")),
            ("drift_scale", 1.0, float_range(0.0, 10.0, "Sensor drift, 1 = nominal.")),
            ("hand_prefix", "rh", described(
                "Hand prefix of topics, joints and frame (rh or lh).")),
            ("explore_objects", [""], described("Objects to explore at start-up, in order.")),
            ("trials_per_object", 1, int_range(1, 10000, "Start-up trials per object.")),
            ("publish_labels", True, described(
                "Put object names into start-up trials' events.")),
        ])
        values["explore_objects"] = [o for o in values["explore_objects"] if o]
        if values["hand_prefix"] not in ("rh", "lh"):
            raise SimulatorError(f"hand_prefix must be 'rh' or 'lh', got {values['hand_prefix']!r}")
        return values

    def _explore(self, req: Explore.Request, res: Explore.Response) -> Explore.Response:
        try:
            answer = self._goals.submit(
                req.object_name, int(req.n_trials), bool(req.publish_label), req.request_id)
        except SimulatorError as exc:  # unknown object, bad count, full queue, reused id
            res.success = False
            res.message = str(exc)
            return res
        ids = answer.trial_ids
        res.success = True
        res.trial_ids = list(ids)
        if answer.repeat:
            res.message = (f"repeat of request_id {req.request_id!r}: its {len(ids)} trial(s) "
                           f"of {req.object_name} were already queued, nothing queued again; "
                           f"{self._goals.pending_trials} pending")
        else:
            res.message = (f"queued {len(ids)} trial(s) of {req.object_name}; "
                           f"{self._goals.pending_trials} pending")
        return res

    def _on_timer(self) -> None:
        now = time.monotonic()
        due = int((now - self._t0_wall) * FRAME_RATE_HZ * self._scale)
        for _ in range(min(MAX_BURST, due - self._published)):
            self._publish(self._goals.tick())
            self._published += 1
        # /clock rides on the frame timer (one wake-up less per message), at most one per
        # wake and on average clock_rate_hz (the due time advances by whole periods).
        if (self._clock_pub is not None and not self._clock_every_frame
                and now >= self._next_clock):
            self._publish_clock()
            self._next_clock = max(self._next_clock + self._clock_period_s,
                                   now - self._clock_period_s)

    def _publish_clock(self) -> None:
        """/clock at the sim time of the newest frame published (never ahead of the data)."""
        if self._clock_pub is not None and self._last_stamp is not None:
            self._clock_pub.publish(Clock(clock=self._last_stamp))

    def _publish(self, tick: Tick) -> None:
        stamp_ns = self._epoch_ns + round(tick.time_s * 1e9)
        stamp = rclpy.time.Time(nanoseconds=stamp_ns).to_msg()
        self._last_stamp = stamp
        if self._clock_every_frame:
            self._publish_clock()
        for event in tick.events:
            trial = ExplorationTrial()
            trial.header.stamp = stamp
            trial.header.frame_id = self._frame_id
            trial.trial_id = event.trial_id
            trial.phase = (ExplorationTrial.PHASE_START if event.phase == "start"
                           else ExplorationTrial.PHASE_END)
            trial.object_name = event.object_name
            trial.sliding_fingers = list(event.sliding_fingers)
            trial.holding_fingers = list(event.holding_fingers)
            self._trial_pub.publish(trial)
        # Serialized directly: the same bytes as a filled BiotacAll, without building the
        # six message objects per frame.
        self._tactile_pub.publish(biotac_all_to_cdr(stamp_ns, tick.frame, self._frame_id))
        joints = self._joint_msg
        joints.header.stamp = stamp
        joints.position = array.array("d", tick.joint_positions.tobytes())
        self._joint_pub.publish(joints)


def main(args: list[str] | None = None) -> None:
    # One thread per explore_object goal that may wait, plus the timer's and a spare.
    run_node(BiotacSimNode, "biotac_sim_node: cannot start: ", (SimulatorError,), args=args,
             executor=lambda: MultiThreadedExecutor(num_threads=MAX_ACTIVE_GOALS + 2))
