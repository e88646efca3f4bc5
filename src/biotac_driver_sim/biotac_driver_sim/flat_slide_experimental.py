"""Experimental options of the flat-slide protocol: models tried, measured and not adopted.

Rounds of simulator work tried models that each moved some statistics towards the
real recordings and others away (``docs/simulator.md``, "What is left"). They are kept
here, off by default, so their numbers can be re-run from the repository
(``python -m experiments.sim_vs_real --experimental composite``):

- the recording session's press: one press factor for every trial of a material's block
  (:class:`RecordingSession`, drawn by the caller with ``session_press_spread``);
- the recording session's stage: the rig's drive vibration (stage, motor, mounting and
  tightening of that day) one log-normal factor on the stage part for every trial of a
  block (``RecordingSession.stage_factor``, drawn with ``session_stage_spread``; the real
  18-141 Hz level follows none of the samples' documented properties);
- the re-touch's pitch: each trial's fingertip lands at a pitch offset that scales the
  electrodes' fluid response (``pitch_spread_deg``);
- the PDC model: a fluid-pressure fluctuation proportional to the press
  (``pdc_fluctuation``, ``pdc_fluctuation_hz``; its floor is the sensor's
  ``pdc_noise_counts``) and the landing's own force over the first 0.1 s
  (``landing_force``);
- the contact-coupled stage: the stage's vibration passed on as ``F/(F + F_half)`` of the
  force on the sample (``stage_half_n``; its press dependence is the sensor's
  ``stage_force_exponent``), and the texture pickup's press dependence
  (``texture_force_exponent``);
- the lagging contact: that transmission following the force on the sample through a
  first-order lag (``stage_lag_s``; the real stage band follows PDC best about 1 s
  late, ``python -m experiments.sim_pac_time``);
- the contact's stiffness passing the stage on: the stage's vibration, a displacement
  ripple, reaches the fingertip as a force through the contact's stiffness, which goes
  as ``F^(1/3)`` (Hertz), so its level follows the force on the sample as ``F^g``
  (``stage_stiffness_exponent``) rather than the fingertip's creep (the real 18-141 Hz
  amplitude follows PDC^0.36 within a trial on the smooth samples,
  ``python -m experiments.sim_texture --physics``);
- the tilted stroke: the sample's surface not parallel to the stage's travel, so the held
  indentation falls by ``indentation_tilt_mrad`` per unit of travel and the fingertip
  lifts off a hard sample once it is used up (the real PDC falls as a ramp, not a creep,
  on three trials in four, and reaches 0 on the hard samples 4-6 s after touch-down);
- the fine roughness averaged over the contact patch: the fine height the skin picks up
  averaged across the slide over the patch's width (``fine_patch_averaging``;
  ``texture.across_patch_transfer``), so a broadband roughness much finer than the patch
  falls as the square root of its correlation length over the patch radius, most on a
  soft sample (a large patch), while a long-period component passes (the real rough
  samples' 18-141 Hz level is below what their height says, the smooth ones' above);
- the stage's vibration through the sample: the rig's drive vibration is a displacement
  ripple of the platform carrying the sample, which reaches the fingertip as a force
  through the sample and the skin, springs in series, so a compliant sample passes on
  ``C_skin / (C_skin + C_sample)`` of what a rigid one does (``stage_through_sample``;
  the real smooth rigid samples are among the loudest in 18-141 Hz);
- the stroke's stage: the rig's drive vibration differing from stroke to stroke, one
  log-normal factor on the stage part of each trial (``trial_stage_spread``; the real PAC
  RMS varies within a block by 0.104 in log, of which the press explains 37 %).

Off (:data:`EXPERIMENTAL_OFF`) they draw no random numbers and change no frame. Their own
random numbers come from streams spawned off the trial's generator, so every other draw
of a seed is the one without them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Final

import numpy as np
from numpy.typing import NDArray
from scipy import signal
from tactile_common.layout import PAC_RATE_HZ

from biotac_driver_sim.config import check_number
from biotac_driver_sim.contact import ELECTRODE_POSITIONS_MM, FINGERTIP_RADIUS_MM
from biotac_driver_sim.errors import ConfigError
from biotac_driver_sim.sensor import unit_lowpass

SESSION_PRESS_LIMIT: Final[float] = 0.7
"""Bound on a session's log press factor (0.5-2x the nominal press)."""
SESSION_STAGE_LIMIT: Final[float] = 1.2
"""Bound on a session's log stage factor (0.3-3.3x the nominal stage level)."""
TRIAL_STAGE_LIMIT: Final[float] = 0.7
"""Bound on a stroke's log stage factor (0.5-2x the session's stage level)."""
PITCH_LIMIT_DEG: Final[float] = 20.0
"""Bound on a trial's pitch offset (a re-touch that far off would be seen and redone)."""
NOMINAL_PITCH_DEG: Final[float] = 45.0
"""Angle between the press direction and the electrode face's normal at the nominal pitch
(the dataset does not give the rig's pitch; the middle of a fingertip's range)."""
FLUID_FOOTPRINT_MM: Final[float] = 5.0
"""Width along the pad over which the press's fluid displacement reaches the electrodes."""
LANDING_TIME_S: Final[float] = 0.1
"""How long the landing's own force lasts before the held press takes over (the real PDC
peaks 40-60 ms after touch-down and settles by 0.13 s, whatever the press)."""
LANDING_FORCE_SPREAD: Final[float] = 0.15
"""Log spread of the landing's force (the real within-block SD of log PDC over the first
0.1 s, unrelated to the trial's press)."""


@dataclass(frozen=True)
class FlatSlideExperimental:
    """Which tried-and-not-adopted models a flat-slide trial uses (all off by default)."""

    session_press_spread: float = 0.0
    """SD of the log press of one recording session (the measured composite: 0.29)."""
    session_stage_spread: float = 0.0
    """SD of the log stage factor of one recording session (0: the same stage level in
    every session, as shipped)."""
    pitch_spread_deg: float = 0.0
    """SD of a trial's re-touch pitch offset, degrees (measured best: 6)."""
    pdc_fluctuation: float = 0.0
    """Relative RMS fluctuation of the PDC the press raises (measured best: 0.08)."""
    pdc_fluctuation_hz: float = 10.0
    """Bandwidth of that fluctuation (50 Hz: white at the frame rate)."""
    landing_force: bool = False
    """The landing's own force (0.15 N, log spread 0.15) over the first 0.1 s."""
    stage_half_n: float = 0.0
    """F_half of the contact-coupled stage, N (0: the stage follows the fingertip's creep;
    measured best 0.03)."""
    texture_force_exponent: float = 0.5
    """Texture pickup ∝ F0^β of the touch-down force (0.5: the contact's √F, today's)."""
    stage_lag_s: float = 0.0
    """Time constant, s, of the lag with which the contact-coupled stage's transmission
    follows the force on the sample (0: at once; needs ``stage_half_n``)."""
    indentation_tilt_mrad: float = 0.0
    """Slope of the sample's surface away from the stage's travel, mrad (0: parallel)."""
    stage_stiffness_exponent: float = 0.0
    """g of the stage part ``∝ (F/F0)^g`` through the contact's stiffness (0: the stage
    follows the fingertip's creep as shipped; Hertz 1/3)."""
    fine_patch_averaging: bool = False
    """The fine height averaged across the slide over the contact patch (incoherently for
    the random roughness, coherently for the sinusoidal components; False: a point pickup
    as shipped)."""
    stage_through_sample: bool = False
    """The stage's displacement ripple passed on through sample and skin in series: the
    stage part times ``C_skin / (C_skin + C_sample)`` (1 on a rigid sample; False: the
    same relative fluctuation on every sample as shipped)."""
    trial_stage_spread: float = 0.0
    """SD of the log stage factor of one stroke (0: every stroke of a session at its
    stage level, as shipped)."""

    def __post_init__(self) -> None:
        check_number("experimental session_press_spread", self.session_press_spread, 0.0, 1.0)
        check_number("experimental session_stage_spread", self.session_stage_spread, 0.0, 0.6)
        check_number("experimental trial_stage_spread", self.trial_stage_spread, 0.0, 0.5)
        check_number("experimental pitch_spread_deg", self.pitch_spread_deg, 0.0, 15.0)
        check_number("experimental pdc_fluctuation", self.pdc_fluctuation, 0.0, 0.2)
        check_number("experimental pdc_fluctuation_hz", self.pdc_fluctuation_hz, 1.0, 50.0)
        for name in ("landing_force", "fine_patch_averaging", "stage_through_sample"):
            if not isinstance(value := getattr(self, name), bool):
                raise ConfigError(f"experimental {name} must be a bool, got {value!r}")
        if self.stage_half_n != 0.0:
            check_number("experimental stage_half_n (0 or a force)", self.stage_half_n,
                         0.005, 1.0)
        check_number("experimental texture_force_exponent", self.texture_force_exponent,
                     0.0, 1.0)
        if self.stage_lag_s != 0.0:
            check_number("experimental stage_lag_s (0 or a time)", self.stage_lag_s,
                         0.05, 5.0)
            if self.stage_half_n == 0.0:
                raise ConfigError("experimental stage_lag_s lags the contact-coupled "
                                  "stage: it needs stage_half_n > 0")
        check_number("experimental indentation_tilt_mrad", self.indentation_tilt_mrad,
                     0.0, 10.0)
        check_number("experimental stage_stiffness_exponent", self.stage_stiffness_exponent,
                     0.0, 1.0)
        if self.stage_stiffness_exponent > 0.0 and self.stage_half_n > 0.0:
            raise ConfigError("experimental stage_stiffness_exponent and stage_half_n are "
                              "two laws of the same transmission: set one")

    @property
    def draws_pdc_extra(self) -> bool:
        """Whether a trial draws the landing's force and the PDC fluctuation's noise."""
        return self.landing_force or self.pdc_fluctuation > 0.0

    def draw(self, rng: np.random.Generator, n_frames: int, contact_force_n: float
             ) -> tuple[float, float | None, NDArray[np.float64] | None]:
        """(pitch offset in degrees, landing force or None, unit PDC noise or None) of one
        trial, each from a stream spawned off ``rng`` (nothing is spawned when off)."""
        pitch = 0.0
        if self.pitch_spread_deg > 0.0:
            z = float(rng.spawn(1)[0].standard_normal())
            pitch = float(np.clip(self.pitch_spread_deg * z, -PITCH_LIMIT_DEG,
                                  PITCH_LIMIT_DEG))
        if not self.draws_pdc_extra:
            return pitch, None, None
        extra = rng.spawn(1)[0]
        landing = contact_force_n * float(np.exp(np.clip(
            LANDING_FORCE_SPREAD * extra.standard_normal(), -0.7, 0.7)))
        white = extra.standard_normal(n_frames)
        return pitch, (landing if self.landing_force else None), white

    def draw_stage_factor(self, rng: np.random.Generator) -> float:
        """One stroke's stage factor over its session's, from a stream spawned off ``rng``
        (1, and nothing spawned, when ``trial_stage_spread`` is 0)."""
        if self.trial_stage_spread == 0.0:
            return 1.0
        return _log_normal_factor(rng.spawn(1)[0], self.trial_stage_spread, TRIAL_STAGE_LIMIT)


EXPERIMENTAL_OFF: Final[FlatSlideExperimental] = FlatSlideExperimental()


@dataclass(frozen=True)
class RecordingSession:
    """What one recording session sets for every trial of it: the real dataset recorded
    each material as one block of 50 trials, with the rig set up anew for its sample."""

    press_factor: float = 1.0
    """The press this session's set-up gives, over the nominal touch-down force."""
    stage_factor: float = 1.0
    """The rig's drive vibration in this session's set-up, over the nominal stage level
    (it scales the stage part of the force fluctuation, whatever the sample)."""

    def __post_init__(self) -> None:
        check_number("recording session press_factor", self.press_factor,
                     math.exp(-SESSION_PRESS_LIMIT), math.exp(SESSION_PRESS_LIMIT))
        check_number("recording session stage_factor", self.stage_factor,
                     math.exp(-SESSION_STAGE_LIMIT), math.exp(SESSION_STAGE_LIMIT))


NO_SESSION: Final[RecordingSession] = RecordingSession()


def draw_session(rng: np.random.Generator, press_spread: float, stage_spread: float = 0.0
                 ) -> RecordingSession:
    """One recording session's set-up: a log-normal press factor of ``press_spread`` and,
    drawn after it only when ``stage_spread`` > 0 (so a press-only session is the same
    draw as before), a log-normal stage factor of ``stage_spread``."""
    if not isinstance(rng, np.random.Generator):
        raise ConfigError(f"rng must be a numpy Generator, got {type(rng).__name__}")
    check_number("session press_spread", press_spread, 0.0, 1.0)
    check_number("session stage_spread", stage_spread, 0.0, 0.6)
    press = _log_normal_factor(rng, press_spread, SESSION_PRESS_LIMIT)
    stage = _log_normal_factor(rng, stage_spread, SESSION_STAGE_LIMIT) if stage_spread else 1.0
    return RecordingSession(press_factor=press, stage_factor=stage)


def _log_normal_factor(rng: np.random.Generator, spread: float, limit: float) -> float:
    """``exp(spread·z)`` of one standard normal draw ``z``, its log clipped to ±``limit``."""
    return math.exp(float(np.clip(spread * rng.standard_normal(), -limit, limit)))


def electrode_pitch_gain(pitch_deg: float, contact_along_mm: float) -> NDArray[np.float64]:
    """(19,) factor on each electrode's fluid response at a pitch offset: the part of the
    indentation along the electrode face's normal, ``cos(θ0 - Δθ)/cos θ0``, times the
    fluid footprint moved along the pad by ``R·Δθ``. 1 everywhere at 0."""
    d = math.radians(pitch_deg)
    t0 = math.radians(NOMINAL_PITCH_DEG)
    shift = FINGERTIP_RADIUS_MM * d
    s = ELECTRODE_POSITIONS_MM[:, 0] - contact_along_mm
    footprint = np.exp((2.0 * shift * s - shift * shift) / (2.0 * FLUID_FOOTPRINT_MM ** 2))
    out: NDArray[np.float64] = math.cos(t0 - d) / math.cos(t0) * footprint
    return out


def landing_blend(time_s: NDArray[np.float64], landing_n: float,
                  force_n: NDArray[np.float64]) -> NDArray[np.float64]:
    """The force with the landing's own over the first :data:`LANDING_TIME_S`."""
    w = np.exp(-((time_s / LANDING_TIME_S) ** 2))
    out: NDArray[np.float64] = w * landing_n + (1.0 - w) * force_n
    return out


def stage_share(level: float, rigid: NDArray[np.float64], force0_n: float,
                relax: NDArray[np.float64], options: FlatSlideExperimental
                ) -> NDArray[np.float64]:
    """The stage part's level over time: following the fingertip's creep (``stage_half_n``
    0) or passed on by the contact as ``F/(F + F_half)`` over its touch-down value, ``F``
    the force on the sample, lagged by ``stage_lag_s`` if set, or through the contact's
    stiffness as ``(F/F0)^g`` (``stage_stiffness_exponent``; ``relax`` at PAC rate)."""
    if options.stage_stiffness_exponent > 0.0:
        stiff: NDArray[np.float64] = level * np.power(np.maximum(relax, 0.0),
                                                      options.stage_stiffness_exponent)
        return stiff
    half_n = options.stage_half_n
    if half_n == 0.0:
        return level * rigid
    force = force0_n * relax
    if options.stage_lag_s > 0.0:
        force = first_order_lag(force, options.stage_lag_s, PAC_RATE_HZ)
    out: NDArray[np.float64] = (level * (force / (force + half_n))
                                / (force0_n / (force0_n + half_n)))
    return out


def stage_transmission(skin_compliance_mm_per_n: float, sample_compliance_mm_per_n: float,
                       options: FlatSlideExperimental) -> float:
    """Share of a rigid sample's stage force that reaches the fingertip: the platform's
    displacement ripple ``δ`` gives ``δ / (C_skin + C_sample)`` through the two springs in
    series, so ``C_skin / (C_skin + C_sample)`` of ``δ / C_skin`` (1 when off)."""
    if not options.stage_through_sample:
        return 1.0
    return skin_compliance_mm_per_n / (skin_compliance_mm_per_n + sample_compliance_mm_per_n)


def indentation_left(velocity_m_s: NDArray[np.float64], indentation_mm: float,
                     options: FlatSlideExperimental) -> NDArray[np.float64]:
    """Share of the touch-down indentation ``indentation_mm`` still held after the stroke's
    travel (``velocity_m_s`` at PAC rate, 0 before touch-down) over a surface sloping away
    by ``indentation_tilt_mrad``; 0 once the fingertip has lifted off."""
    travel_mm = np.cumsum(velocity_m_s) * (1000.0 / PAC_RATE_HZ)
    out: NDArray[np.float64] = np.maximum(
        1.0 - options.indentation_tilt_mrad * 1e-3 * travel_mm / indentation_mm, 0.0)
    return out


def first_order_lag(x: NDArray[np.float64], time_constant_s: float, rate_hz: float
                    ) -> NDArray[np.float64]:
    """``x`` through a causal first-order lag, starting settled at ``x[0]``."""
    a = math.exp(-1.0 / (time_constant_s * rate_hz))
    out, _ = signal.lfilter([1.0 - a], [1.0, -a], x, zi=[a * float(x[0])])
    return np.asarray(out, dtype=np.float64)


def pdc_fluctuation(pdc: NDArray[np.float64], white: NDArray[np.float64],
                    options: FlatSlideExperimental, frame_rate_hz: float
                    ) -> NDArray[np.float64]:
    """The press-raised PDC with its own relative fluctuation (white at half the frame
    rate and above, else low-passed at ``pdc_fluctuation_hz``)."""
    fluct = (white if options.pdc_fluctuation_hz >= 0.5 * frame_rate_hz
             else unit_lowpass(white, options.pdc_fluctuation_hz, frame_rate_hz))
    out: NDArray[np.float64] = pdc * (1.0 + options.pdc_fluctuation * fluct)
    return out
