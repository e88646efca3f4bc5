"""Conversions from BiotacAll / ExplorationTrial message objects to numpy and events.

Duck-typed on the field names, so the same functions serve rclpy messages in
the live node and rosbags-deserialised messages in the bag reader: both paths
build identical frames from identical messages. No ROS module is imported.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt
from biotac_driver_sim.errors import MessageLayoutError
from biotac_driver_sim.messages import biotac_all_to_frame

from texture_features.errors import SourceFormatError
from texture_features.events import StampedTrialEvent


def stamp_to_ns(stamp: Any) -> int:
    """builtin_interfaces/Time (sec, nanosec) as integer nanoseconds."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def frame_from_biotac_all(msg: Any) -> tuple[int, npt.NDArray[np.float64]]:
    """(header stamp in ns, frame (5, 44) float64) from a BiotacAll message.

    The layout checks are the driver package's (one reader of the message for the whole
    project); a wrong finger, PAC or electrode count raises SourceFormatError.
    """
    try:
        frame = biotac_all_to_frame(msg)
    except MessageLayoutError as exc:
        raise SourceFormatError(f"BiotacAll: {exc}") from None
    return stamp_to_ns(msg.header.stamp), frame.astype(np.float64)


def event_from_exploration_trial(msg: Any) -> StampedTrialEvent:
    """StampedTrialEvent from an ExplorationTrial message (header stamp, phase, object_name)."""
    return StampedTrialEvent(
        trial_id=int(msg.trial_id),
        phase=int(msg.phase),
        stamp_ns=stamp_to_ns(msg.header.stamp),
        label=str(msg.object_name),
        sliding_fingers=tuple(str(f) for f in msg.sliding_fingers),
    )
