"""ROS 2 node computing one TextureDescriptor per exploration trial from /rh/tactile.

Frames (sensor-data QoS) and trial events go into the library's TrialAssembler, which
tolerates dropped, duplicated and out-of-order frames; each ended trial's window of
sliding fingers goes through the same descriptor function as the offline readers, so
live and offline descriptors are identical on the same frames.

The node needs no sim time (``use_sim_time`` only costs it the /clock traffic): trials are
windowed by header stamps, and the grace timer, which releases an ended trial when the
stream stops, runs on the steady clock and reads the stream's time as the newest frame's
stamp plus the wall time since that frame arrived. So the same node serves a live
simulator at any time_scale and a replayed bag.
"""

from __future__ import annotations

import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from tactile_common.node import declare_parameters, described, diagnostics, float_range, run_node
from tactile_common.qos import EVENT_QOS, SENSOR_STREAM_QOS

from tactile_common import topics
from tactile_interfaces.msg import BiotacAll, ExplorationTrial, TextureDescriptor
from texture_features.assembler import AssemblerConfig, TrialAssembler
from texture_features.descriptors import DEFAULT_BLOCKS, DescriptorConfig, descriptor_names
from texture_features.errors import TextureFeaturesError
from texture_features.messages import event_from_exploration_trial, frame_from_biotac_all_cdr
from texture_features.trial import TrialWindow


class TextureFeaturesNode(Node):
    """Subscribes the tactile stream and trial events, publishes descriptors."""

    def __init__(self) -> None:
        super().__init__("texture_features")
        p = declare_parameters(self, [
            ("blocks", list(DEFAULT_BLOCKS), described(
                "Descriptor blocks, in the library's order (docs/features.md).")),
            ("tactile_topic", topics.TACTILE, described("BiotacAll stream to read.")),
            ("grace_s", 0.01, float_range(
                0.0, 5.0, "How long after a trial's end late frames are still waited for.")),
            ("max_trial_s", 60.0, float_range(
                1.0, 600.0, "A trial open longer than this is abandoned.")),
        ])
        self._config = DescriptorConfig(blocks=tuple(str(b) for b in p["blocks"]))
        self._names = list(descriptor_names(self._config))
        self._assembler = TrialAssembler(AssemblerConfig(
            grace_s=float(p["grace_s"]), max_trial_s=float(p["max_trial_s"])), source="live")
        events = EVENT_QOS
        self._pub = self.create_publisher(TextureDescriptor, "~/descriptors", events)
        self._diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, 10)
        # Raw: the frame is read straight from the CDR bytes (biotac_all_from_cdr), without
        # building six message objects per frame; other encodings take the message path.
        # No default event handlers: a best-effort volatile reader matches every writer, so
        # the incompatible-QoS one cannot fire, and each handler is one more entity in every
        # executor wait, which this subscription causes 400 times a second at time_scale 4.
        self.create_subscription(
            BiotacAll, str(p["tactile_topic"]), self._on_frame,
            SENSOR_STREAM_QOS, raw=True,
            event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False))
        self.create_subscription(ExplorationTrial, topics.TRIAL, self._on_event, events)
        self.create_timer(0.05, self._on_timer, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._newest_stamp_ns: int | None = None
        self._newest_arrival_ns = 0
        self._last_error = ""
        self._published = 0
        self._latency_ms: list[float] = []
        self._last_diag = time.monotonic()
        self.get_logger().info(f"{len(self._names)} descriptor values per trial")

    def _on_frame(self, data: bytes) -> None:
        try:
            try:
                stamp, frame = frame_from_biotac_all_cdr(
                    data, lambda raw: deserialize_message(raw, BiotacAll))
            except RuntimeError as exc:  # rclpy's RCLError: bytes that are no BiotacAll
                self._error(f"frame refused: not a serialized BiotacAll ({exc})")
                return
            if self._newest_stamp_ns is None or stamp > self._newest_stamp_ns:
                self._newest_stamp_ns, self._newest_arrival_ns = stamp, time.monotonic_ns()
            self._emit(self._assembler.add_frame(stamp, frame))
        except TextureFeaturesError as exc:
            self._error(f"frame refused: {exc}")

    def _on_event(self, msg: ExplorationTrial) -> None:
        try:
            self._emit(self._assembler.add_event(event_from_exploration_trial(msg)))
        except TextureFeaturesError as exc:
            self._error(f"trial event refused: {exc}")

    def _on_timer(self) -> None:
        if self._newest_stamp_ns is not None:
            waited = time.monotonic_ns() - self._newest_arrival_ns
            self._emit(self._assembler.poll(self._newest_stamp_ns + waited))
        if time.monotonic() - self._last_diag >= 1.0:
            self._publish_diagnostics()

    def _emit(self, trials: list[TrialWindow]) -> None:
        for trial in trials:
            t0 = time.perf_counter()
            try:
                values = trial.descriptor(self._config)
            except TextureFeaturesError as exc:
                self._error(f"no descriptor: {exc}")
                continue
            msg = TextureDescriptor()
            if trial.stamps_ns.size:
                end = int(trial.stamps_ns[-1])
                msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(end, 1_000_000_000)
            msg.header.frame_id = "rh_distal"
            msg.trial_id = trial.trial_id
            msg.values = np.asarray(values, dtype=np.float64).tolist()
            msg.names = self._names
            msg.fingers = list(trial.fingers)
            msg.label = trial.label
            msg.missing_fraction = float(trial.missing_fraction)
            self._pub.publish(msg)
            self._published += 1
            self._latency_ms.append((time.perf_counter() - t0) * 1e3)
            if trial.missing_fraction > 0.05:
                self.get_logger().warning(
                    f"trial {trial.trial_id}: {trial.missing_fraction:.1%} of frames missing")

    def _error(self, text: str) -> None:
        self._last_error = text
        self.get_logger().warning(text)

    def _publish_diagnostics(self) -> None:
        self._last_diag = time.monotonic()
        stats = self._assembler.stats
        lat = self._latency_ms[-100:]
        pairs = {
            "descriptors_published": self._published,
            "frames_received": stats.frames_received,
            "duplicate_frames": stats.duplicate_frames,
            "late_frames_dropped": stats.late_frames_dropped,
            "abandoned_trials": stats.abandoned_trials,
            "buffered_frames": self._assembler.buffered_frames,
            "compute_ms_median": f"{float(np.median(lat)):.3f}" if lat else "",
        }
        level = DiagnosticStatus.WARN if self._last_error else DiagnosticStatus.OK
        self._diag.publish(diagnostics(self, level, self._last_error or "ok", pairs))


def main(args: list[str] | None = None) -> None:
    run_node(TextureFeaturesNode, "texture_features_node: cannot start: ",
             (TextureFeaturesError,), args=args)
