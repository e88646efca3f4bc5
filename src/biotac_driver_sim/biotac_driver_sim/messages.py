"""Conversion between frames and BioTac message fields, duck-typed (no ROS import).

``frame_to_biotac_fields`` gives the field values of one ``tactile_interfaces/Biotac``
for a (44,) frame row; ``biotac_all_to_frame`` reads any object with the
``BiotacAll`` layout (``msg.tactiles[i].pac``, ``.pdc``, ``.tac``, ``.tdc``,
``.electrodes``), so rclpy messages and rosbags-deserialised ones both work.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from biotac_driver_sim.errors import MessageLayoutError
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

_INT16 = np.iinfo(np.int16)


def _as_int16(values: ArrayLike, what: str) -> NDArray[np.int16]:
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


def frame_to_biotac_fields(frame_row: ArrayLike) -> dict[str, Any]:
    """Field values of one Biotac message for a (44,) frame row in the shared layout.

    ``pac0``/``pac1`` are the first two PAC samples; list fields are plain ``int`` lists.
    """
    row = _as_int16(frame_row, "frame row")
    if row.shape != (N_COLUMNS,):
        raise MessageLayoutError(f"frame row must have shape ({N_COLUMNS},), got {row.shape}")
    pac = [int(v) for v in row[PAC]]
    return {
        "pac0": pac[0],
        "pac1": pac[1],
        "pac": pac,
        "pdc": int(row[PDC]),
        "tac": int(row[TAC]),
        "tdc": int(row[TDC]),
        "electrodes": [int(v) for v in row[ELECTRODES]],
    }


def frame_to_biotac_all_fields(frame: ArrayLike) -> list[dict[str, Any]]:
    """Field values of the five Biotac messages of a BiotacAll for a (5, 44) frame."""
    arr = _as_int16(frame, "frame")
    if arr.shape != (N_FINGERS, N_COLUMNS):
        raise MessageLayoutError(
            f"frame must have shape ({N_FINGERS}, {N_COLUMNS}), got {arr.shape}"
        )
    return [frame_to_biotac_fields(row) for row in arr]


def biotac_to_row(tactile: Any) -> NDArray[np.int16]:
    """The (44,) frame row of one Biotac-like message."""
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
    row = np.empty(N_COLUMNS, dtype=np.int16)
    row[[TDC, TAC, PDC]] = _as_int16([tdc, tac, pdc], "tdc/tac/pdc")
    row[PAC] = pac_arr
    row[ELECTRODES] = ele_arr
    return row


def biotac_all_to_frame(msg: Any) -> NDArray[np.int16]:
    """The (5, 44) int16 frame of a BiotacAll-like message (fingers ff, mf, rf, lf, th)."""
    tactiles = getattr(msg, "tactiles", None)
    if not isinstance(tactiles, Sequence | np.ndarray):
        raise MessageLayoutError("message has no 'tactiles' sequence")
    if len(tactiles) != N_FINGERS:
        raise MessageLayoutError(f"expected {N_FINGERS} tactiles, got {len(tactiles)}")
    rows = []
    for name, tactile in zip(FINGERS, tactiles, strict=True):
        try:
            rows.append(biotac_to_row(tactile))
        except MessageLayoutError as exc:
            raise MessageLayoutError(f"finger {name}: {exc}") from None
    return np.stack(rows)
