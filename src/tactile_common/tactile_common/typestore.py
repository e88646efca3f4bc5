"""The one place the project builds a rosbags typestore with tactile_interfaces messages.

Bags are read and written without a ROS installation: the message classes
come from the package's .msg texts, registered on top of the Jazzy standard
types. The .msg directory is the explicit argument, else the installed
package share (ament_index_python), else the source tree next to this package.
BiotacAll is encoded by tactile_common.messages (CDR bytes); ExplorationTrial objects for
a bag writer come from :func:`exploration_trial_message`, built from plain fields.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Final

from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from tactile_common.errors import MessageTypesError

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
            raise MessageTypesError(f"{path}: not a directory with .msg files")
        return path
    installed = _installed_msg_dir()
    if installed is not None:
        return installed
    source = Path(__file__).resolve().parents[2] / PACKAGE / "msg"
    if source.is_dir():
        return source
    raise MessageTypesError(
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


def exploration_trial_message(
    store: Typestore,
    *,
    trial_id: int,
    phase: int,
    stamp_ns: int,
    object_name: str,
    sliding_fingers: tuple[str, ...],
    holding_fingers: tuple[str, ...] = (),
    frame_id: str = "",
) -> Any:
    """An ExplorationTrial message object (for bag writers), from its fields."""
    return store.types[EXPLORATION_TRIAL](
        header=_header(store, stamp_ns, frame_id),
        trial_id=trial_id,
        phase=phase,
        object_name=object_name,
        sliding_fingers=list(sliding_fingers),
        holding_fingers=list(holding_fingers),
    )
