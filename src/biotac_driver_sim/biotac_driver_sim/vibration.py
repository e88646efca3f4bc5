"""Dynamic pressure (PAC) of a fingertip sliding over a texture, before the band-pass.

Three physical sources add up: the skin riding over the surface heights (frequency
v/λ for every spatial period λ; amplitude growing with force and speed, damped by a
compliant surface), normal-force changes passed on to the fluid (coarse texture and
grip ripple), and stick-slip: a breakaway at each stroke reversal and, while sliding,
quasi-periodic slips at the rate the skin's tangential spring needs to reload the
static-kinetic friction gap. Each slip rings the skin/fluid resonance.
"""

from __future__ import annotations

from typing import Final

import numpy as np
from numpy.typing import NDArray
from scipy import signal

from biotac_driver_sim.contact import SKIN_COMPLIANCE_MM_PER_N
from biotac_driver_sim.objects import Friction

VIBRATION_COUNTS_PER_UM: Final[float] = 6.0
REFERENCE_SPEED_M_S: Final[float] = 0.02
REFERENCE_FORCE_N: Final[float] = 0.5
PRESSURE_COUNTS_PER_N: Final[float] = 20000.0
"""PAC counts per newton of normal-force change. The nominal sensitivities (PDC slope
~640 counts/N times 36.5/0.37 Pa per count) would give ~63 000; a third of that keeps
grip and curvature force ripples from saturating PAC, as the real sensor's fluid
coupling at these frequencies is weaker than its static one."""
SLIP_COUNTS_PER_N: Final[float] = 1500.0
TANGENTIAL_STIFFNESS_N_PER_M: Final[float] = 300.0
MAX_SLIP_RATE_HZ: Final[float] = 400.0
SLIP_DECAY_S: Final[float] = 0.003
REVERSAL_FRICTION_FLOOR: Final[float] = 0.05
TRANSMISSION_RIGID: Final[float] = 0.06
"""Share of a sliding finger's vibration reaching a holding finger through a rigid object."""


def compliance_transmission(compliance_mm_per_n: float) -> float:
    """How much surface vibration a compliant object passes to the skin (1 = rigid)."""
    return float(1.0 / np.sqrt(1.0 + compliance_mm_per_n / SKIN_COMPLIANCE_MM_PER_N))


def texture_vibration(
    fine_um: NDArray[np.float64],
    velocity_m_s: NDArray[np.float64],
    force_n: float,
    compliance_mm_per_n: float,
) -> NDArray[np.float64]:
    """PAC counts from the skin riding over the surface heights ``fine_um``."""
    gain = (
        VIBRATION_COUNTS_PER_UM
        * np.sqrt(max(force_n, 0.0) / REFERENCE_FORCE_N)
        * compliance_transmission(compliance_mm_per_n)
    )
    speed_factor = np.sqrt(np.abs(velocity_m_s) / REFERENCE_SPEED_M_S)
    out: NDArray[np.float64] = gain * speed_factor * fine_um
    return out


def slip_impulses(
    rng: np.random.Generator,
    velocity_m_s: NDArray[np.float64],
    rate_hz: float,
    force_n: float,
    friction: Friction,
    compliance_mm_per_n: float,
) -> NDArray[np.float64]:
    """Impulse train (counts) of stick-slip events along the stroke."""
    n = velocity_m_s.size
    impulses = np.zeros(n)
    gap = friction.static - friction.kinetic
    transmission = compliance_transmission(compliance_mm_per_n)
    moving = np.sign(velocity_m_s)
    reversals = np.flatnonzero((moving[1:] != moving[:-1]) & (moving[1:] != 0)) + 1
    if reversals.size:
        breakaway = (
            SLIP_COUNTS_PER_N * force_n * (gap + REVERSAL_FRICTION_FLOOR)
            * (1.0 + friction.stick_slip) * transmission
        )
        impulses[reversals] += breakaway * rng.lognormal(0.0, 0.3, reversals.size)
    if gap <= 0.0 or friction.stick_slip <= 0.0:
        return impulses
    # While sliding, the skin's tangential spring reloads the static-kinetic gap at rate
    # k_t |v| / (gap F); each reload ends in a slip whose size grows with the gap and the
    # surface's stick-slip propensity.
    rate = np.minimum(
        TANGENTIAL_STIFFNESS_N_PER_M * np.abs(velocity_m_s) / (gap * max(force_n, 1e-3)),
        MAX_SLIP_RATE_HZ,
    )
    phase = np.cumsum(rate / rate_hz) + np.cumsum(rng.normal(0.0, 0.02, n))
    events = np.flatnonzero(np.diff(np.floor(phase), prepend=0.0) > 0)
    if events.size:
        amplitude = SLIP_COUNTS_PER_N * gap * force_n * friction.stick_slip * transmission
        impulses[events] += amplitude * rng.lognormal(0.0, 0.4, events.size)
    return impulses


def ring(impulses: NDArray[np.float64], resonance_hz: float, rate_hz: float) -> NDArray[np.float64]:
    """Each impulse excites the damped skin/fluid resonance."""
    t = np.arange(int(8 * SLIP_DECAY_S * rate_hz)) / rate_hz
    kernel = np.exp(-t / SLIP_DECAY_S) * np.sin(2.0 * np.pi * resonance_hz * t)
    out: NDArray[np.float64] = signal.oaconvolve(impulses, kernel)[: impulses.size]
    return out
