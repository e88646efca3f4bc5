"""Conversions from BiotacAll / ExplorationTrial message objects to numpy and events.

Duck-typed on the field names, so the same functions serve rclpy messages in
the live node and rosbags-deserialised messages in the bag reader: both paths
build identical frames from identical messages. No ROS module is imported.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt
from tactile_common.errors import MessageLayoutError
from tactile_common.messages import biotac_all_from_cdr, biotac_all_to_frame

from texture_features.errors import SourceFormatError
from texture_features.events import StampedTrialEvent


def stamp_to_ns(stamp: Any) -> int:
    """builtin_interfaces/Time (sec, nanosec) as integer nanoseconds."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def frame_from_biotac_all(msg: Any) -> tuple[int, npt.NDArray[np.int16]]:
    """(header stamp in ns, frame (5, 44) int16, as the sensor gives it) from a BiotacAll.

    The assembler makes the one float64 copy it keeps. The layout checks are
    tactile_common's (one reader of the message for the whole project); a wrong finger,
    PAC or electrode count raises SourceFormatError.
    """
    try:
        frame = biotac_all_to_frame(msg)
    except MessageLayoutError as exc:
        raise SourceFormatError(f"BiotacAll: {exc}") from None
    return stamp_to_ns(msg.header.stamp), frame


def frame_from_biotac_all_cdr(
    data: bytes, deserialize: Callable[[bytes], Any]
) -> tuple[int, npt.NDArray[np.int16]]:
    """(header stamp in ns, frame (5, 44) int16) from a BiotacAll's CDR bytes.

    The bytes are read directly when they have the plain layout (the live stream's and a
    bag's frames, hundreds a second); anything else is deserialised by ``deserialize`` and
    read by :func:`frame_from_biotac_all`, which says what is wrong with it.
    """
    fast = biotac_all_from_cdr(data)
    if fast is None:
        return frame_from_biotac_all(deserialize(data))
    return fast


def event_from_exploration_trial(msg: Any) -> StampedTrialEvent:
    """StampedTrialEvent from an ExplorationTrial message (header stamp, phase, object_name)."""
    return StampedTrialEvent(
        trial_id=int(msg.trial_id),
        phase=int(msg.phase),
        stamp_ns=stamp_to_ns(msg.header.stamp),
        label=str(msg.object_name),
        sliding_fingers=tuple(str(f) for f in msg.sliding_fingers),
    )


def trial_message_fields(event: StampedTrialEvent) -> dict[str, Any]:
    """The ExplorationTrial fields of an event (the inverse of event_from_exploration_trial),
    as keyword arguments of tactile_common.typestore.exploration_trial_message."""
    return {
        "trial_id": event.trial_id,
        "phase": event.phase,
        "stamp_ns": event.stamp_ns,
        "object_name": event.label,
        "sliding_fingers": event.sliding_fingers,
    }
