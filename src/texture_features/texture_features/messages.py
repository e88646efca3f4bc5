"""Conversions from BiotacAll / ExplorationTrial message objects to numpy and events.

Duck-typed on the field names, so the same functions serve rclpy messages in
the live node and rosbags-deserialised messages in the bag reader: both paths
build identical frames from identical messages. No ROS module is imported.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt
from biotac_driver_sim.layout import (
    ELECTRODES,
    FINGERS,
    N_COLUMNS,
    N_ELECTRODES,
    N_FINGERS,
    N_PAC,
    PAC,
    PDC,
    TAC,
    TDC,
)

from texture_features.errors import SourceFormatError
from texture_features.events import TrialEvent


def stamp_to_ns(stamp: Any) -> int:
    """builtin_interfaces/Time (sec, nanosec) as integer nanoseconds."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def frame_from_biotac_all(msg: Any) -> tuple[int, npt.NDArray[np.float64]]:
    """(header stamp in ns, frame (5, 44) float64) from a BiotacAll message.

    The per-frame PAC samples are taken from ``pac`` (pac0/pac1 repeat its
    first two). Raises SourceFormatError for a wrong finger, PAC or electrode count.
    """
    tactiles = list(msg.tactiles)
    if len(tactiles) != N_FINGERS:
        raise SourceFormatError(
            f"BiotacAll: expected {N_FINGERS} tactiles ({', '.join(FINGERS)}), got {len(tactiles)}"
        )
    frame = np.empty((N_FINGERS, N_COLUMNS), dtype=np.float64)
    for i, t in enumerate(tactiles):
        pac = np.asarray(t.pac, dtype=np.float64).reshape(-1)
        ele = np.asarray(t.electrodes, dtype=np.float64).reshape(-1)
        if pac.size != N_PAC:
            raise SourceFormatError(
                f"BiotacAll finger {FINGERS[i]}: expected {N_PAC} PAC samples, got {pac.size}"
            )
        if ele.size != N_ELECTRODES:
            raise SourceFormatError(
                f"BiotacAll finger {FINGERS[i]}: expected {N_ELECTRODES} electrodes, got {ele.size}"
            )
        frame[i, TDC] = t.tdc
        frame[i, TAC] = t.tac
        frame[i, PDC] = t.pdc
        frame[i, PAC] = pac
        frame[i, ELECTRODES] = ele
    return stamp_to_ns(msg.header.stamp), frame


def event_from_exploration_trial(msg: Any) -> TrialEvent:
    """TrialEvent from an ExplorationTrial message (header stamp, phase, object_name)."""
    return TrialEvent(
        trial_id=int(msg.trial_id),
        phase=int(msg.phase),
        stamp_ns=stamp_to_ns(msg.header.stamp),
        label=str(msg.object_name),
        sliding_fingers=tuple(str(f) for f in msg.sliding_fingers),
    )
