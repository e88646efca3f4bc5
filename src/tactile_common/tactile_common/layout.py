"""The BioTac frame and Shadow Hand layouts every package shares.

One frame of one fingertip is 44 numbers in the column order of the real dataset
(``tdc, tac, pdc, pac1..pac22, ele1..ele19``), so simulated, recorded and real
trials flow through the same code as arrays of shape (n_frames, n_fingers, 44).
"""

from typing import Final

FINGERS: Final[tuple[str, ...]] = ("ff", "mf", "rf", "lf", "th")
N_FINGERS: Final[int] = len(FINGERS)
N_PAC: Final[int] = 22
N_ELECTRODES: Final[int] = 19
FRAME_RATE_HZ: Final[float] = 100.0
PAC_RATE_HZ: Final[float] = FRAME_RATE_HZ * N_PAC
ADC_MAX: Final[int] = 4095

COLUMNS: Final[tuple[str, ...]] = (
    "tdc",
    "tac",
    "pdc",
    *(f"pac{i}" for i in range(1, N_PAC + 1)),
    *(f"ele{i}" for i in range(1, N_ELECTRODES + 1)),
)
N_COLUMNS: Final[int] = len(COLUMNS)

TDC: Final[int] = 0
TAC: Final[int] = 1
PDC: Final[int] = 2
PAC: Final[slice] = slice(3, 3 + N_PAC)
ELECTRODES: Final[slice] = slice(3 + N_PAC, 3 + N_PAC + N_ELECTRODES)

JOINTS: Final[tuple[str, ...]] = (
    tuple(f"FFJ{i}" for i in range(1, 5))
    + tuple(f"MFJ{i}" for i in range(1, 5))
    + tuple(f"RFJ{i}" for i in range(1, 5))
    + tuple(f"LFJ{i}" for i in range(1, 6))
    + tuple(f"THJ{i}" for i in range(1, 6))
    + tuple(f"WRJ{i}" for i in range(1, 3))
)
"""The 24 Shadow Hand joints without the hand prefix; J1 is the distal joint."""


def joint_names(prefix: str = "rh") -> tuple[str, ...]:
    """Joint names as published on /joint_states, e.g. ``rh_FFJ1``."""
    return tuple(f"{prefix}_{j}" for j in JOINTS)


def finger_index(name: str) -> int:
    """Index of a fingertip name in FINGERS, with a clear error for unknown names."""
    try:
        return FINGERS.index(name)
    except ValueError:
        raise ValueError(f"unknown finger {name!r}; expected one of {', '.join(FINGERS)}") from None


_FINGER_LIMITS_DEG: Final[tuple[tuple[float, float], ...]] = (
    (0.0, 90.0), (0.0, 90.0), (-15.0, 90.0), (-20.0, 20.0)
)
JOINT_LIMITS_DEG: Final[tuple[tuple[float, float], ...]] = (
    _FINGER_LIMITS_DEG * 3
    + _FINGER_LIMITS_DEG + ((0.0, 45.0),)
    + ((-15.0, 90.0), (-40.0, 40.0), (-12.0, 12.0), (0.0, 70.0), (-60.0, 60.0))
    + ((-40.0, 28.0), (-28.0, 10.0))
)
"""Shadow Hand joint limits (lower, upper) in degrees, aligned with JOINTS."""
N_JOINTS: Final[int] = len(JOINTS)
