"""The one codec of ``tactile_interfaces/BiotacAll``: frames <-> messages, no ROS import.

A frame is an int16 (5, 44) array in the shared column layout (tactile_common.layout).
:func:`biotac_all_to_cdr` is the encoder (the simulator publishes its bytes);
:func:`biotac_all_from_cdr` reads the same bytes back (the feature node's fast path) and
:func:`biotac_all_to_frame` reads any deserialised object with the ``BiotacAll`` layout
(``msg.tactiles[i].pac``, ``.pdc``, ``.tac``, ``.tdc``, ``.electrodes``), rclpy's and
rosbags' alike, saying what is wrong when the layout is not the BioTac one.
"""

from __future__ import annotations

import array
import functools
import struct
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tactile_common.errors import MessageLayoutError
from tactile_common.layout import (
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

_INT16 = np.iinfo(np.int16)
_INT16_MIN, _INT16_MAX = int(_INT16.min), int(_INT16.max)


def _as_int16(values: ArrayLike, what: str) -> NDArray[np.int16]:
    # Fast path for what the readers get (int16 by construction, nothing to check):
    # rclpy's array.array('h') and rosbags' int16 numpy arrays. The feature node converts
    # 15 fields per frame, at 400 frames a second at time_scale 4.
    if isinstance(values, array.array) and values.typecode == "h":
        return np.frombuffer(values, dtype=np.int16)
    if isinstance(values, np.ndarray) and values.dtype == np.int16:
        return values
    arr = np.asarray(values)
    if arr.dtype == np.bool_ or not (
        np.issubdtype(arr.dtype, np.integer) or np.issubdtype(arr.dtype, np.floating)
    ):
        raise MessageLayoutError(f"{what} must be numeric, got dtype {arr.dtype}")
    if np.issubdtype(arr.dtype, np.floating) and not (
        np.all(np.isfinite(arr)) and np.all(arr == np.round(arr))
    ):
        raise MessageLayoutError(f"{what} must hold whole numbers")
    if arr.size and (arr.min() < _INT16.min or arr.max() > _INT16.max):
        raise MessageLayoutError(f"{what} out of int16 range [{_INT16.min}, {_INT16.max}]")
    out: NDArray[np.int16] = arr.astype(np.int16)
    return out


def biotac_to_row(tactile: Any) -> NDArray[np.int16]:
    """The (44,) frame row of one Biotac-like message."""
    row = np.empty(N_COLUMNS, dtype=np.int16)
    _fill_row(tactile, row)
    return row


def _fill_row(tactile: Any, row: NDArray[np.int16]) -> None:
    try:
        pac, electrodes = tactile.pac, tactile.electrodes
        tdc, tac, pdc = tactile.tdc, tactile.tac, tactile.pdc
    except AttributeError as exc:
        raise MessageLayoutError(f"not a Biotac message: {exc}") from exc
    pac_arr = _as_int16(pac, "pac")
    ele_arr = _as_int16(electrodes, "electrodes")
    if pac_arr.shape != (N_PAC,):
        raise MessageLayoutError(f"pac must have {N_PAC} samples, got {pac_arr.size}")
    if ele_arr.shape != (N_ELECTRODES,):
        raise MessageLayoutError(f"electrodes must have {N_ELECTRODES} values, got {ele_arr.size}")
    scalars = (tdc, tac, pdc)
    if all(type(v) is int and _INT16_MIN <= v <= _INT16_MAX for v in scalars):
        row[TDC], row[TAC], row[PDC] = scalars  # rclpy's int fields: nothing to convert
    else:
        row[[TDC, TAC, PDC]] = _as_int16(list(scalars), "tdc/tac/pdc")
    row[PAC] = pac_arr
    row[ELECTRODES] = ele_arr


def biotac_all_to_frame(msg: Any) -> NDArray[np.int16]:
    """The (5, 44) int16 frame of a BiotacAll-like message (fingers ff, mf, rf, lf, th)."""
    tactiles = getattr(msg, "tactiles", None)
    if not isinstance(tactiles, Sequence | np.ndarray):
        raise MessageLayoutError("message has no 'tactiles' sequence")
    if len(tactiles) != N_FINGERS:
        raise MessageLayoutError(f"expected {N_FINGERS} tactiles, got {len(tactiles)}")
    frame = np.empty((N_FINGERS, N_COLUMNS), dtype=np.int16)
    for name, tactile, row in zip(FINGERS, tactiles, frame, strict=True):
        try:
            _fill_row(tactile, row)
        except MessageLayoutError as exc:
            raise MessageLayoutError(f"finger {name}: {exc}") from None
    return frame


# -- BiotacAll as CDR bytes ----------------------------------------------------------------
# The stream runs at 100 Hz x time_scale, and building or reading five nested Python message
# objects per frame is most of what the simulator and the feature node spend per frame
# beyond rclpy itself. These two functions write and read the serialized form directly
# (rclpy publishes bytes as they are and hands raw subscriptions the bytes). The layout is
# plain CDR (little endian, the encapsulation ROS 2's middlewares use, XCDR1): each field
# aligned to its size relative to the end of the 4-byte encapsulation header.
_CDR_LE = b"\x00\x01\x00\x00"


def _align(offset: int, size: int) -> int:
    return (offset + size - 1) // size * size


@functools.lru_cache(maxsize=8)
def _cdr_layout(frame_id_bytes: int) -> tuple[int, NDArray[np.intp], NDArray[np.intp],
                                              tuple[tuple[int, int], ...]]:
    """(total size, int16 slot of every frame column (5, 44), int16 slots of pac0/pac1
    (5, 2), (offset, expected length) of every sequence length field), for a frame_id of
    ``frame_id_bytes`` bytes; offsets count from the buffer start (int16 slot = offset/2)."""
    o = 12 + frame_id_bytes + 1  # stamp (8), string length (4), characters and the NUL
    columns = np.empty((N_FINGERS, N_COLUMNS), dtype=np.intp)
    pac01 = np.empty((N_FINGERS, 2), dtype=np.intp)
    lengths: list[tuple[int, int]] = []
    for i in range(N_FINGERS):
        o = _align(o, 2)
        pac01[i] = (4 + o) // 2, (4 + o) // 2 + 1
        o = _align(o + 4, 4)
        lengths.append((4 + o, N_PAC))
        columns[i, PAC] = (4 + o + 4) // 2 + np.arange(N_PAC)
        o += 4 + 2 * N_PAC
        columns[i, PDC], columns[i, TAC], columns[i, TDC] = (4 + o) // 2 + np.arange(3)
        o = _align(o + 6, 4)
        lengths.append((4 + o, N_ELECTRODES))
        columns[i, ELECTRODES] = (4 + o + 4) // 2 + np.arange(N_ELECTRODES)
        o += 4 + 2 * N_ELECTRODES
    return 4 + o, columns, pac01, tuple(lengths)


@functools.lru_cache(maxsize=8)
def _cdr_template(frame_id: str) -> bytes:
    """The serialized BiotacAll with every value 0 but the frame_id and the sequence lengths."""
    name = frame_id.encode()
    size, _, _, lengths = _cdr_layout(len(name))
    buf = bytearray(size)
    buf[:4] = _CDR_LE
    struct.pack_into(f"<I{len(name)}s", buf, 12, len(name) + 1, name)
    for offset, n in lengths:
        struct.pack_into("<I", buf, offset, n)
    return bytes(buf)


def biotac_all_to_cdr(stamp_ns: int, frame: NDArray[np.int16], frame_id: str) -> bytes:
    """The serialized ``BiotacAll`` of an int16 (5, 44) frame (pac0/pac1 the first two PAC
    samples), byte for byte what rclpy's
    serialize_message makes of the same message."""
    if frame.dtype != np.int16 or frame.shape != (N_FINGERS, N_COLUMNS):
        raise MessageLayoutError(
            f"frame must be int16 ({N_FINGERS}, {N_COLUMNS}), got {frame.dtype} {frame.shape}")
    _, columns, pac01, _ = _cdr_layout(len(frame_id.encode()))
    buf = bytearray(_cdr_template(frame_id))
    slots = np.frombuffer(buf, dtype="<i2")
    slots[columns] = frame
    slots[pac01] = frame[:, PAC.start : PAC.start + 2]
    sec, nanosec = divmod(int(stamp_ns), 1_000_000_000)
    struct.pack_into("<iI", buf, 4, sec, nanosec)
    return bytes(buf)


def biotac_all_from_cdr(data: bytes) -> tuple[int, NDArray[np.int16]] | None:
    """(header stamp in ns, int16 (5, 44) frame) of a serialized ``BiotacAll``, or None when
    the bytes are not the plain little-endian layout with 22 PAC samples and 19 electrodes
    per finger (then deserialize the message and use :func:`biotac_all_to_frame`, which
    says what is wrong)."""
    if len(data) < 16 or data[:2] != _CDR_LE[:2]:
        return None
    sec, nanosec, name_bytes = struct.unpack_from("<iII", data, 4)
    if name_bytes < 1 or name_bytes > len(data):
        return None
    size, columns, _, lengths = _cdr_layout(name_bytes - 1)
    # The middleware may pad the payload to a multiple of 4 bytes.
    if len(data) not in (size, _align(size, 4)) or any(
            struct.unpack_from("<I", data, offset)[0] != n for offset, n in lengths):
        return None
    frame: NDArray[np.int16] = np.frombuffer(data, dtype="<i2")[columns].astype(np.int16)
    return sec * 1_000_000_000 + nanosec, frame
