"""Finger motion: sliding strokes at the fingertip and the 24 Shadow Hand joint angles.

A sliding finger strokes back and forth over a fixed path with a near-constant plateau
speed and smooth reversals; holding fingers stay flexed around the object. Joint angles
follow from the grasp aperture (how far the fingers close) and the stroke (how far the
sliding fingers pitch), and stay within the Shadow limits.
"""

from __future__ import annotations

import math
from typing import Final

import numpy as np
from numpy.typing import NDArray
from tactile_common.layout import FINGERS, JOINT_LIMITS_DEG, JOINTS, N_JOINTS

_REVERSAL_SHARPNESS: Final[float] = 4.0
"""v(t) = v0·clip(K sin(2πt/T), -1, 1): a plateau at v0 with smooth reversals."""
_theta = np.linspace(0.0, np.pi, 20001)
_HALF_CYCLE_FILL: Final[float] = float(
    np.trapezoid(np.minimum(1.0, _REVERSAL_SHARPNESS * np.sin(_theta)), _theta) / np.pi
)
SPEED_JITTER: Final[float] = 0.02
"""Relative standard deviation of the slow speed fluctuation of the finger controller."""
FINGER_LEVER_M: Final[float] = 0.08
THUMB_LEVER_M: Final[float] = 0.06

JOINT_LOWER: Final[NDArray[np.float64]] = np.radians([lo for lo, _ in JOINT_LIMITS_DEG])
JOINT_UPPER: Final[NDArray[np.float64]] = np.radians([hi for _, hi in JOINT_LIMITS_DEG])


def _joint(name: str) -> int:
    return JOINTS.index(name)


_FINGER_JOINTS: Final[dict[str, tuple[int, int, int, int]]] = {
    f: (_joint(f"{f.upper()}J1"), _joint(f"{f.upper()}J2"), _joint(f"{f.upper()}J3"),
        _joint(f"{f.upper()}J4"))
    for f in FINGERS[:4]
}
_LFJ5: Final[int] = _joint("LFJ5")
_TH: Final[tuple[int, int, int, int, int]] = tuple(  # type: ignore[assignment]
    _joint(f"THJ{i}") for i in range(1, 6)
)
_WR: Final[tuple[int, int]] = (_joint("WRJ1"), _joint("WRJ2"))


def smooth_noise(
    rng: np.random.Generator, n: int, rate_hz: float, knot_hz: float
) -> NDArray[np.float64]:
    """Slow random signal of roughly unit variance with content below about ``knot_hz``:
    Gaussian knots, linearly interpolated, then smoothed over one knot interval so it
    has no corners (corners would leak broadband energy into the PAC band)."""
    width = max(1, round(rate_hz / knot_hz))
    n_knots = math.ceil((n + width) * knot_hz / rate_hz) + 2
    knots = rng.standard_normal(n_knots)
    t = np.arange(n + width) * (knot_hz / rate_hz)
    line = np.interp(t, np.arange(n_knots), knots)
    csum = np.concatenate(([0.0], np.cumsum(line)))
    out: NDArray[np.float64] = (csum[width : width + n] - csum[:n]) * (1.2 / width)
    return out


def stroke_motion(
    rng: np.random.Generator,
    n_samples: int,
    rate_hz: float,
    speed_m_s: float,
    stroke_length_m: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Position along the path (m) and velocity (m/s) of a fingertip stroking back and
    forth from rest: plateau speed ``speed_m_s``, stroke length ``stroke_length_m``."""
    period = 2.0 * stroke_length_m / (_HALF_CYCLE_FILL * speed_m_s)
    t = np.arange(n_samples) / rate_hz
    shape = np.clip(_REVERSAL_SHARPNESS * np.sin((2.0 * np.pi / period) * t), -1.0, 1.0)
    jitter = 1.0 + SPEED_JITTER * smooth_noise(rng, n_samples, rate_hz, 5.0)
    direction = 1.0 if rng.random() < 0.5 else -1.0
    velocity = (direction * speed_m_s) * shape * jitter
    position = np.cumsum(velocity) / rate_hz
    return position, velocity


def rest_posture() -> NDArray[np.float64]:
    """Open hand between trials: fingers lifted off the object, thumb half opposed."""
    q = np.zeros(N_JOINTS)
    for j1, j2, j3, _ in _FINGER_JOINTS.values():
        q[[j1, j2, j3]] = 0.15
    q[_LFJ5] = 0.05
    q[_TH[0]], q[_TH[3]] = 0.2, 0.6
    return q


def grasp_posture(
    grasp_width_mm: float, sliding: tuple[int, ...], rng: np.random.Generator
) -> NDArray[np.float64]:
    """Joint angles with the holding fingers closed on an object of this aperture and the
    sliding fingers resting on its surface, with small trial-to-trial variation."""
    flex = float(np.clip(1.45 - 0.011 * grasp_width_mm, 0.35, 1.3))
    q = np.zeros(N_JOINTS)
    for i, (j1, j2, j3, j4) in enumerate(_FINGER_JOINTS.values()):
        f = flex - (0.1 if i in sliding else 0.0)
        q[j1], q[j2], q[j3], q[j4] = 0.75 * f, f, 0.85 * f, 0.0
    q[_LFJ5] = 0.3 if 3 not in sliding else 0.15
    thumb_flex = flex - (0.1 if 4 in sliding else 0.0)
    q[list(_TH)] = (0.6 * thumb_flex, 0.25, 0.05, 1.05, 0.25)
    q[_WR[0]], q[_WR[1]] = -0.1, 0.0
    q += rng.normal(0.0, 0.03, N_JOINTS)
    out: NDArray[np.float64] = np.clip(q, JOINT_LOWER, JOINT_UPPER)
    return out


def joint_trajectory(
    base: NDArray[np.float64],
    stroke_positions_m: NDArray[np.float64],
    sliding: tuple[int, ...],
    rng: np.random.Generator,
) -> NDArray[np.float64]:
    """(n_frames, 24) joint angles: ``base`` plus the sliding fingers' stroke motion.

    ``stroke_positions_m`` is (n_frames, 5), the fingertip position along its path
    (ignored for holding fingers). A finger pitches at MCP and PIP to move its tip.
    """
    n = stroke_positions_m.shape[0]
    q = np.repeat(base[None, :], n, axis=0)
    for finger in sliding:
        x = stroke_positions_m[:, finger] - stroke_positions_m[:, finger].mean()
        if finger < 4:
            j1, j2, j3, _ = _FINGER_JOINTS[FINGERS[finger]]
            d = x / FINGER_LEVER_M
            q[:, j3] += d
            q[:, j2] += 0.5 * d
            q[:, j1] += 0.35 * d
        else:
            d = x / THUMB_LEVER_M
            q[:, _TH[4]] += d
            q[:, _TH[3]] += 0.3 * d
    q += rng.normal(0.0, 0.002, q.shape)
    out: NDArray[np.float64] = np.clip(q, JOINT_LOWER, JOINT_UPPER)
    return out
