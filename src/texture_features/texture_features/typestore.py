"""The one place the project builds a rosbags typestore with tactile_interfaces messages.

Bags are read and written without a ROS installation: the message classes
come from the package's .msg texts, registered on top of the Jazzy standard
types. The .msg directory is the explicit argument, else the installed
package share (ament_index_python), else the source tree next to this package.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Final

import numpy as np
import numpy.typing as npt
from biotac_driver_sim.layout import ELECTRODES, N_COLUMNS, N_FINGERS, PAC, PDC, TAC, TDC
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from texture_features.errors import SourceFormatError
from texture_features.events import StampedTrialEvent

PACKAGE: Final[str] = "tactile_interfaces"
BIOTAC_ALL: Final[str] = f"{PACKAGE}/msg/BiotacAll"
EXPLORATION_TRIAL: Final[str] = f"{PACKAGE}/msg/ExplorationTrial"
TEXTURE_DESCRIPTOR: Final[str] = f"{PACKAGE}/msg/TextureDescriptor"


def _installed_msg_dir() -> Path | None:
    try:
        from ament_index_python.packages import (  # type: ignore[import-not-found,unused-ignore]
            PackageNotFoundError,
            get_package_share_directory,
        )
    except ImportError:
        return None
    try:
        share = Path(get_package_share_directory(PACKAGE))
    except (PackageNotFoundError, ValueError, LookupError, OSError):
        return None
    msg_dir = share / "msg"
    return msg_dir if msg_dir.is_dir() else None


def find_msg_dir(msg_dir: str | Path | None = None) -> Path:
    """Directory holding tactile_interfaces' .msg files (see the module doc for the order)."""
    if msg_dir is not None:
        path = Path(msg_dir)
        if not path.is_dir() or not any(path.glob("*.msg")):
            raise SourceFormatError(f"{path}: not a directory with .msg files")
        return path
    installed = _installed_msg_dir()
    if installed is not None:
        return installed
    source = Path(__file__).resolve().parents[2] / PACKAGE / "msg"
    if source.is_dir():
        return source
    raise SourceFormatError(
        f"cannot find the {PACKAGE} .msg files: package not installed (ament index) and "
        f"{source} absent; pass the msg directory explicitly"
    )


def tactile_typestore(msg_dir: str | Path | None = None) -> Typestore:
    """Jazzy typestore plus every tactile_interfaces message found in msg_dir."""
    directory = find_msg_dir(msg_dir)
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for path in sorted(directory.glob("*.msg")):
        text = path.read_text(encoding="utf-8")
        types.update(get_types_from_msg(text, f"{PACKAGE}/msg/{path.stem}"))
    store.register(types)
    return store


def _header(store: Typestore, stamp_ns: int, frame_id: str) -> Any:
    time_cls = store.types["builtin_interfaces/msg/Time"]
    header_cls = store.types["std_msgs/msg/Header"]
    sec, nanosec = divmod(int(stamp_ns), 1_000_000_000)
    return header_cls(stamp=time_cls(sec=sec, nanosec=nanosec), frame_id=frame_id)


def biotac_all_message(
    store: Typestore,
    stamp_ns: int,
    frame: npt.ArrayLike,
    frame_id: str = "rh_distal",
) -> Any:
    """A BiotacAll message object for a (5, 44) frame of integer counts (for bag writers)."""
    f = np.asarray(frame)
    if f.shape != (N_FINGERS, N_COLUMNS):
        raise SourceFormatError(f"frame must be ({N_FINGERS}, {N_COLUMNS}), got {f.shape}")
    counts = np.rint(f).astype(np.int16)
    biotac_cls = store.types[f"{PACKAGE}/msg/Biotac"]
    tactiles = [
        biotac_cls(
            pac0=int(c[PAC][0]),
            pac1=int(c[PAC][1]),
            pac=np.ascontiguousarray(c[PAC]),
            pdc=int(c[PDC]),
            tac=int(c[TAC]),
            tdc=int(c[TDC]),
            electrodes=np.ascontiguousarray(c[ELECTRODES]),
        )
        for c in counts
    ]
    return store.types[BIOTAC_ALL](header=_header(store, stamp_ns, frame_id), tactiles=tactiles)


def exploration_trial_message(
    store: Typestore,
    event: StampedTrialEvent,
    holding_fingers: tuple[str, ...] = (),
    frame_id: str = "",
) -> Any:
    """An ExplorationTrial message object for a StampedTrialEvent (for bag writers)."""
    return store.types[EXPLORATION_TRIAL](
        header=_header(store, event.stamp_ns, frame_id),
        trial_id=event.trial_id,
        phase=event.phase,
        object_name=event.label,
        sliding_fingers=list(event.sliding_fingers),
        holding_fingers=list(holding_fingers),
    )
