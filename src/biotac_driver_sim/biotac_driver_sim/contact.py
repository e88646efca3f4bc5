"""Static contact mechanics of the fingertip: contact patch, electrodes and PDC.

The skin is pressed onto the core under the contact patch; electrodes near the patch see
the conductive fluid layer thin and their readings drop, far electrodes rise a little as
fluid is pushed towards them, and the fluid pressure (PDC) rises with the normal force
and saturates near 2 N. The patch size follows a Hertz-like law in force, effective
curvature and compliance, so curvature and compliance shape the electrode pattern. A
press held at a fixed indentation (the flat-slide protocol) relaxes as the fingertip and
the sample, springs in series, creep.
"""

from __future__ import annotations

import math
from typing import Final

import numpy as np
from numpy.typing import NDArray

from biotac_driver_sim.objects import Geometry

FINGERTIP_RADIUS_MM: Final[float] = 8.0
CORE_RADIUS_MM: Final[float] = 7.0
SKIN_COMPLIANCE_MM_PER_N: Final[float] = 1.0
PATCH_RADIUS_AT_1N_MM: Final[float] = 4.0
MAX_PATCH_RADIUS_MM: Final[float] = 9.0
ELECTRODE_FOOTPRINT_MM: Final[float] = 3.0
ELECTRODE_GAIN_COUNTS_PER_N: Final[float] = 1000.0
ELECTRODE_MAX_DROP: Final[float] = 900.0
ELECTRODE_FAR_RISE_PER_N: Final[float] = 12.0
PDC_MAX_RISE: Final[float] = 450.0
PDC_SATURATION_N: Final[float] = 0.7
SAMPLE_CREEP_TIME_S: Final[float] = 2.0
"""Retardation time of the sample's creep under the held press (its ``creep_fraction``):
a few seconds, the short-term creep of polymer foams, textiles and polypropylene at low
stress; longer-term creep adds little within an 8 s trial."""
SHEAR_SHIFT_MM_PER_N: Final[float] = 3.0
ROLL_MM_PER_MM: Final[float] = 0.15
SHEAR_TRAVEL_MM: Final[float] = 1.0
"""Sliding distance over which the skin's tangential deflection builds up after a
reversal (it takes twice this to swing from full backward to full forward shear)."""
FORCE_CONTROL_RESIDUAL: Final[float] = 0.15
"""Share of a path-induced indentation change the finger force control leaves in place."""
MAX_PATH_INDENTATION_MM: Final[float] = 0.3

# Electrode sites on the core, unrolled: (distance from the tip apex along the pad in mm,
# angle around the finger axis in degrees, 0 = pad centre). Derived from the approximate
# electrode coordinates used by public BioTac drivers (core axis x distal, pad at -z):
# E7-E10 sit round the tip, E17-E19 on the pad's centre line, E2/E3/E5 and E12/E13/E15
# flank the pad, E1/E4/E6 and E11/E14/E16 are on the sides.
_ELECTRODE_SITES: Final[tuple[tuple[float, float], ...]] = (
    (6.6, -77.0), (10.7, -43.7), (14.2, -43.7), (16.0, -77.0), (18.5, -43.7), (21.4, -77.0),
    (1.7, 0.0), (3.7, -30.3), (3.7, 30.3), (6.0, 0.0),
    (6.6, 77.0), (10.7, 43.7), (14.2, 43.7), (16.0, 77.0), (18.5, 43.7), (21.4, 77.0),
    (10.8, 0.0), (17.8, 0.0), (21.6, 0.0),
)
ELECTRODE_POSITIONS_MM: Final[NDArray[np.float64]] = np.array(
    [(s, CORE_RADIUS_MM * math.radians(phi)) for s, phi in _ELECTRODE_SITES]
)
"""(19, 2) electrode sites on the unrolled core: (along the pad, lateral arc length)."""
ELECTRODE_POSITIONS_MM.setflags(write=False)


def contact_radii_mm(
    geometry: Geometry, compliance_mm_per_n: float, force_n: float
) -> tuple[float, float]:
    """Contact patch half-widths (across, along the object's principal axes), in mm.

    Hertz: a ∝ (F R_eff C)^(1/3) per principal direction, with R_eff combining the
    fingertip and object curvatures and C the skin plus object compliance. Edges get a
    longer footprint along the edge.
    """
    force = max(force_n, 1e-3)
    compliance = 1.0 + compliance_mm_per_n / SKIN_COMPLIANCE_MM_PER_N
    radii = []
    for r_obj in geometry.principal_radii_mm():
        r_eff = 1.0 / (1.0 / FINGERTIP_RADIUS_MM + 1.0 / r_obj)
        a = PATCH_RADIUS_AT_1N_MM * (force * (r_eff / FINGERTIP_RADIUS_MM) * compliance) ** (
            1.0 / 3.0
        )
        radii.append(min(a, MAX_PATCH_RADIUS_MM))
    across, along = radii
    if geometry.shape == "edged":
        along = min(1.5 * along, MAX_PATCH_RADIUS_MM)
    return across, along


def contact_stiffness_n_per_mm(compliance_mm_per_n: float) -> float:
    """Normal stiffness of skin and object in series (force per mm of surface height)."""
    return 1.0 / (SKIN_COMPLIANCE_MM_PER_N + compliance_mm_per_n)


def electrode_deltas(
    force_n: NDArray[np.float64],
    centre_mm: NDArray[np.float64],
    radii_mm: tuple[float, float],
    orientation_rad: float,
    gains: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Change of the 19 electrode readings, (n_frames, 19) counts.

    ``force_n`` (n,) is the normal force per frame, ``centre_mm`` (n, 2) the contact
    centre on the unrolled core, ``radii_mm`` the patch half-widths whose first axis is
    turned by ``orientation_rad`` from the pad's long axis, ``gains`` (19,) the
    sensor's electrode gains.
    """
    c, s = math.cos(orientation_rad), math.sin(orientation_rad)
    rot = np.array([[c, -s], [s, c]])
    # Pressure under a Hertz patch of radius a has a standard deviation near a/2.
    cov = rot @ np.diag([(radii_mm[0] / 2.0) ** 2, (radii_mm[1] / 2.0) ** 2]) @ rot.T
    cov += np.eye(2) * ELECTRODE_FOOTPRINT_MM**2
    inv = np.linalg.inv(cov)
    norm = ELECTRODE_FOOTPRINT_MM**2 / math.sqrt(float(np.linalg.det(cov)))
    d = ELECTRODE_POSITIONS_MM[None, :, :] - centre_mm[:, None, :]
    quad = np.einsum("nei,ij,nej->ne", d, inv, d)
    pressure = force_n[:, None] * norm * np.exp(-0.5 * quad)
    drop = ELECTRODE_MAX_DROP * (
        1.0 - np.exp(-(ELECTRODE_GAIN_COUNTS_PER_N / ELECTRODE_MAX_DROP) * gains * pressure)
    )
    out: NDArray[np.float64] = ELECTRODE_FAR_RISE_PER_N * force_n[:, None] - drop
    return out


def pdc_delta(force_n: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rise of the static fluid pressure: linear at low force, saturating near 2 N."""
    out: NDArray[np.float64] = PDC_MAX_RISE * (
        1.0 - np.exp(-np.maximum(force_n, 0.0) / PDC_SATURATION_N)
    )
    return out


def skin_shear(position_mm: NDArray[np.float64]) -> NDArray[np.float64]:
    """Tangential skin deflection in [-1, 1] (1 = full kinetic friction forward).

    An elastic-plastic (play) model: after each reversal the deflection changes with the
    distance slid, at 1/SHEAR_TRAVEL_MM, until it saturates when the skin slips. Strokes
    are monotonic between reversals, so it is evaluated per stroke without a loop.
    """
    step = np.diff(position_mm, prepend=position_mm[:1])
    direction = np.sign(step)
    moving = direction != 0
    if not moving.any():
        return np.zeros_like(position_mm)
    # carry the last nonzero direction forward so pauses do not start new strokes
    first = int(np.argmax(moving))
    idx = np.where(moving, np.arange(direction.size), first)
    np.maximum.accumulate(idx, out=idx)
    held = direction[idx]
    stroke = np.cumsum(np.diff(held, prepend=held[0]) != 0)
    start = np.flatnonzero(np.diff(stroke, prepend=-1) != 0)
    # a stroke starts where the previous one turned, one sample before its first step
    origin = position_mm[np.maximum(start - 1, 0)][stroke]
    initial = np.where(stroke == 0, 0.0, -held)
    out: NDArray[np.float64] = np.clip(
        initial + (position_mm - origin) / SHEAR_TRAVEL_MM, -1.0, 1.0
    )
    return out


def contact_centre_track(
    start_mm: NDArray[np.float64],
    force_n: NDArray[np.float64],
    shear: NDArray[np.float64],
    stroke_position_mm: NDArray[np.float64],
    kinetic_friction: float,
) -> NDArray[np.float64]:
    """Contact centre per frame, (n, 2): the skin shears along the stroke with the friction
    force (``shear`` from :func:`skin_shear`) and the contact rolls as the finger pitches."""
    shear = SHEAR_SHIFT_MM_PER_N * kinetic_friction * force_n * shear
    centre = np.repeat(start_mm[None, :], force_n.size, axis=0)
    centre[:, 0] += shear + ROLL_MM_PER_MM * (stroke_position_mm - stroke_position_mm.mean())
    return centre


def path_curvature_per_mm(geometry: Geometry, slide_angle_rad: float) -> float:
    """Curvature of the object surface along the sliding direction (normal section).

    ``slide_angle_rad`` is the angle between the slide direction and the object's first
    principal axis (across a cylinder or edge); Euler's formula combines the two.
    """
    r_across, r_along = geometry.principal_radii_mm()
    c = math.cos(slide_angle_rad) ** 2
    return c / r_across + (1.0 - c) / r_along


def path_force_change_n(
    geometry: Geometry,
    compliance_mm_per_n: float,
    slide_angle_rad: float,
    stroke_position_mm: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Normal-force change as a fingertip strokes over a curved surface.

    The tip moves on a nearly straight path while a convex surface falls away by
    x²/(2R) from the stroke centre; the force control removes most, not all, of the
    resulting indentation change.
    """
    x = stroke_position_mm - 0.5 * (stroke_position_mm.max() + stroke_position_mm.min())
    curvature = path_curvature_per_mm(geometry, slide_angle_rad)
    drop = np.minimum(0.5 * curvature * x**2, MAX_PATH_INDENTATION_MM)
    stiffness = contact_stiffness_n_per_mm(compliance_mm_per_n)
    out: NDArray[np.float64] = -FORCE_CONTROL_RESIDUAL * stiffness * (drop - drop.mean())
    return out


def held_indentation_force(
    rigid_relaxation: NDArray[np.float64], skin_compliance: float, sample_compliance: float,
    sample_creep: NDArray[np.float64] | float = 1.0,
) -> NDArray[np.float64]:
    """Force over the touch-down force while the indentation is held, sample in series.

    ``rigid_relaxation`` is that ratio on a rigid sample (the fingertip's own relaxation).
    Quasi-static springs in series: the fingertip's compliance grows as its force on a
    rigid sample relaxes (``c_s / g(t)``), the sample's as it creeps (``c_m·k(t)``,
    ``sample_creep``; 1: an elastic sample), and the held indentation ``F0·(c_s + c_m)``
    gives ``F(t)/F0 = (c_s + c_m) / (c_s / g(t) + c_m·k(t))``: ``g(t)`` on a rigid sample,
    towards ``1/k(t)`` on one much softer than the fingertip."""
    g = np.maximum(rigid_relaxation, 1e-9)
    out: NDArray[np.float64] = (skin_compliance + sample_compliance) / (
        skin_compliance / g + sample_compliance * np.asarray(sample_creep))
    return out


def sample_creep(time_s: NDArray[np.float64], creep_fraction: float) -> NDArray[np.float64]:
    """The sample's compliance over its touch-down value after ``time_s`` under the press:
    grows by ``creep_fraction`` with :data:`SAMPLE_CREEP_TIME_S` (one retardation time)."""
    out: NDArray[np.float64] = 1.0 + creep_fraction * (
        1.0 - np.exp(-np.maximum(time_s, 0.0) / SAMPLE_CREEP_TIME_S))
    return out
