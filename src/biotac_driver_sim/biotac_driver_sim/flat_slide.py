"""The real dataset's exploration protocol: one fingertip pressed on a flat sample and slid.

The recordings of ``biotac_slide_20_50`` are one BioTac pressed lightly on a flat material
and slid across it in one direction, 6 s or 8 s per trial. A library with
``protocol: flat_slide`` is explored this way: the first finger (ff) touches down on the
sample at the start of the window (the thermal transient starts there), is held at a
fixed indentation while a stage slides it at a constant speed, and the contact force
relaxes as the skin and fluid creep under that fixed indentation (the real PDC falls by
about two thirds over a trial). The sample is a spring in series with the fingertip: the
more of the held indentation a compliant sample takes, the less the fingertip's creep
relaxes the force (the real PDC falls to nothing on wood, board and paper, by a half on
foams and piles), and a sample that creeps (its ``creep_fraction``) gives way too. The
other four fingers are lifted and rest.

The surface physics (texture heights, vibration, stick-slip, the contact patch, heat) are
the in-hand protocol's modules; what differs is the motion, the force history and the
sensor model's constants, which were calibrated against half of the real materials
(:data:`FLAT_SLIDE_SENSOR`, see ``docs/simulator.md``). The in-hand protocol is unchanged.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Final

import numpy as np
from numpy.typing import NDArray
from scipy import signal
from tactile_common.layout import (
    ELECTRODES,
    FINGERS,
    FRAME_RATE_HZ,
    N_COLUMNS,
    N_ELECTRODES,
    N_FINGERS,
    N_PAC,
    PAC,
    PAC_RATE_HZ,
    PDC,
    TAC,
    TDC,
)

from biotac_driver_sim import flat_slide_experimental as fx
from biotac_driver_sim.config import SynthesisConfig, check_number
from biotac_driver_sim.contact import (
    contact_radii_mm,
    contact_stiffness_n_per_mm,
    electrode_deltas,
    held_indentation_force,
    pdc_delta,
    sample_creep,
)
from biotac_driver_sim.errors import ConfigError
from biotac_driver_sim.kinematics import JOINT_LOWER, JOINT_UPPER, rest_posture, smooth_noise
from biotac_driver_sim.objects import ObjectSpec, Protocol
from biotac_driver_sim.sensor import NOISE_STD, Drift, HandSensors, quantise, unit_lowpass
from biotac_driver_sim.synthesis import (
    DEFAULT_CONFIG,
    PRE_ROLL_S,
    TEMPERATURE_DIFFERENCE_K,
    Trial,
    TrialParameters,
    generate_trial,
    start_drift,
    surface_pickup,
)
from biotac_driver_sim.thermal import contact_factor, thermal_deltas
from biotac_driver_sim.vibration import PRESSURE_COUNTS_PER_N

SLIDING_FINGER: Final[str] = "ff"
"""The one finger that touches the sample (the dataset has one BioTac)."""
CONTACT_FORCE_N: Final[float] = 0.15
"""Nominal normal force at touch-down: a light press (the dataset's README gives none;
its PDC offsets of a few tens of counts mean well under the in-hand 0.4-0.7 N)."""
CONTACT_FORCE_SPREAD: Final[float] = 0.1
"""Relative standard deviation of the touch-down force from trial to trial, fitted with
:data:`RELAXATION_SPREAD` (below) on the within-material spreads of the calibration half."""
RELAXATION_SPREAD: Final[float] = 0.0
"""Standard deviation of the log of the relaxation time from trial to trial (how fast the
press creeps is not the same every time), fitted with the force spread and the stage
part's force exponent on the within-material spreads of PAC RMS and PDC delta of the
calibration half (``python -m experiments.sim_vs_real --fit-spread``: force 0-0.2 x
relaxation 0-0.6 x exponent 0 or 1, 20 trials per odd-numbered material, seed 0, scored
on the quartiles over the materials of each coefficient of variation; simulated median
CVs 0.089 and 0.131 against the real 0.093 and 0.167). 0: with the held press in series a
varying relaxation spreads PAC RMS more than the real rig's."""
SLIDE_SPEED_M_S: Final[float] = 0.015
"""Stage speed: 1.5 cm/s, 12 cm over an 8 s trial."""
SPEED_SPREAD: Final[float] = 0.05
SPEED_JITTER: Final[float] = 0.03
"""Relative slow fluctuation of the stage speed (content below 5 Hz)."""
ACCELERATION_S: Final[float] = 0.3
"""Time the stage takes to reach its speed after touch-down."""
DURATIONS_S: Final[tuple[float, ...]] = (6.0, 8.0)
DURATION_WEIGHTS: Final[tuple[float, ...]] = (0.05, 0.95)
"""Trial lengths and their shares, as in the dataset (50 trials of 6 s, 950 of 8 s)."""
CONTACT_ALONG_MM: Final[tuple[float, float]] = (8.0, 14.0)
CONTACT_LATERAL_STD_MM: Final[float] = 1.0


@dataclass(frozen=True)
class FlatSlideSensor:
    """Sensor constants of the flat-slide protocol, calibrated on half of the real materials.

    Each has a physical range (``PHYSICAL_RANGES``) checked on construction, so a
    calibration cannot drift into values no BioTac has.
    """

    pac_band_hz: tuple[float, float] = (10.0, 1040.0)
    """Corners of the PAC band-pass (the data sheet: 10-1040 Hz)."""
    pac_noise_counts: float = 2.0
    """White noise of PAC (ADC and amplifier), counts RMS."""
    drag_counts_per_n: float = 20000.0
    """PAC counts per newton of force change while sliding (the fluid sees part of it)."""
    drag_fluctuation: float = 0.2
    """Relative RMS fluctuation of the friction force per unit ``µk·(1 + stick_slip)``."""
    stage_fluctuation: float = 0.0
    """Relative RMS fluctuation of the contact force that the rig's own motion (stage drive
    and guide) imposes whatever the material: the PAC level common to all materials."""
    stage_force_exponent: float = 1.0
    """How the stage part grows with the trial's touch-down force: ``∝ F0^p`` (1: in
    proportion, 0: the same for every press), always following the relaxation in time."""
    drag_bandwidth_hz: float = 10.0
    """Content of both fluctuations (stage and finger compliance)."""
    vibration_gain: float = 1.0
    """Scale of the texture vibration and stick-slip pickup (how much of the high-band PAC
    power is the surface rather than noise)."""
    pdc_gain: float = 1.0
    """Scale of the PDC force response (1 = the in-hand 643 counts/N slope)."""
    electrode_contact_gain: float = 1.0
    """Scale of the in-hand electrode drop under the patch."""
    electrode_fluid_counts_per_n: tuple[float, ...] = (0.0,) * N_ELECTRODES
    """Per-electrode change per newton from the fluid the press pushes around the core (the
    sign is lost in the dataset's offsets)."""
    electrode_noise_counts: float = 3.0
    """White noise of each electrode, counts RMS."""
    pdc_noise_counts: float = 1.5
    """White noise of PDC, counts RMS."""
    relaxed_fraction: float = 0.35
    """Fraction of the touch-down force the contact relaxes towards on a rigid sample
    (fixed indentation, all of it taken by the fingertip)."""
    relaxation_time_s: float = 3.0
    """Time constant of that relaxation."""
    skin_compliance_mm_per_n: float = 1.0
    """The fingertip's compliance (skin and fluid) at the touch-down force, in series with
    the sample's ``compliance_mm_per_n``: it decides how much of the held indentation the
    fingertip takes and so how far its creep relaxes the force (1: the in-hand contact
    model's ``contact.SKIN_COMPLIANCE_MM_PER_N``)."""

    def __post_init__(self) -> None:
        for name, (low, high) in PHYSICAL_RANGES.items():
            value = getattr(self, name)
            values = value if isinstance(value, tuple) else (value,)
            for v in values:
                check_number(f"flat-slide sensor {name}", v, low, high)
        if len(self.pac_band_hz) != 2 or self.pac_band_hz[0] >= self.pac_band_hz[1]:
            raise ConfigError(f"pac_band_hz must be (low, high), got {self.pac_band_hz!r}")
        if len(self.electrode_fluid_counts_per_n) != N_ELECTRODES:
            raise ConfigError(
                f"electrode_fluid_counts_per_n needs {N_ELECTRODES} values, "
                f"got {len(self.electrode_fluid_counts_per_n)}"
            )

    def replace(self, **changes: object) -> FlatSlideSensor:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)  # type: ignore[arg-type]


PHYSICAL_RANGES: Final[dict[str, tuple[float, float]]] = {
    "pac_band_hz": (1.0, 1100.0),
    "pac_noise_counts": (0.5, 30.0),
    "drag_counts_per_n": (0.0, 63000.0),
    "drag_fluctuation": (0.0, 1.0),
    "stage_fluctuation": (0.0, 1.0),
    "stage_force_exponent": (0.0, 1.0),
    "drag_bandwidth_hz": (0.5, 50.0),
    "vibration_gain": (0.05, 20.0),
    "pdc_gain": (0.1, 3.0),
    "electrode_contact_gain": (0.0, 3.0),
    "electrode_fluid_counts_per_n": (-3000.0, 3000.0),
    "electrode_noise_counts": (0.2, 10.0),
    "pdc_noise_counts": (0.2, 10.0),
    "relaxed_fraction": (0.05, 1.0),
    "relaxation_time_s": (0.3, 30.0),
    "skin_compliance_mm_per_n": (0.1, 5.0),
}
"""Bounds a real BioTac's constants lie in: the PAC corners inside the ADC's Nyquist band,
the drag coupling at most the nominal pressure sensitivity (~63 000 counts/N, see
``vibration.PRESSURE_COUNTS_PER_N``), gains within a few times nominal, noise of a
fraction of a count to tens of counts, relaxation between not at all and to 5 %, the
fingertip's compliance from a tenth to a few millimetres per newton (a fluid-filled pad
indents by millimetres under a newton)."""

FLAT_SLIDE_SENSOR: Final[FlatSlideSensor] = FlatSlideSensor(
    pac_band_hz=(6.0, 1040.0),
    pac_noise_counts=7.34,
    drag_counts_per_n=20000.0,
    drag_fluctuation=0.0,
    stage_fluctuation=0.281,
    stage_force_exponent=0.0,
    drag_bandwidth_hz=6.0,
    vibration_gain=5.0,
    pdc_gain=1.24,
    electrode_contact_gain=0.03,
    electrode_fluid_counts_per_n=(
        551.0, 5.23, 37.4, 85.6, 70.7, 60.3, 3.51, 0.00234, 0.00219, 0.00169,
        846.0, 44.8, 58.8, 182.0, 125.0, 107.0, 3.09, 93.5, 110.0,
    ),
    electrode_noise_counts=3.0,
    pdc_noise_counts=1.5,
    relaxed_fraction=0.05,
    relaxation_time_s=2.0,
    skin_compliance_mm_per_n=1.0,
)
"""The calibrated constants, for the held press in series (``held_indentation_force``):
``python -m experiments.sim_vs_real --fit-contact`` (fingertip compliance 1 mm/N,
``relaxed_fraction`` 0.05, ``relaxation_time_s`` 2 of a grid, seed 0, 6 trials of each
odd-numbered real material, scored on the contact medians and the pooled quartiles of PDC
and of its relaxation, no labels), then one round of ``--fit --keep-shapes`` (PDC gain and
fluid responses by moments, the stage's share 1 of the force fluctuation, vibration gain 5
and PAC noise 7.34 from the label-free noise/vibration split; cost 0.528), rounded to three
digits, then the PAC high-pass corner and the fluctuation's bandwidth by ``--fit-spectrum``
(6 Hz and 6 Hz of a 4 x 6 grid, the stage level re-set to the PAC RMS at each point: 0.281;
scored on the spectral medians, cost 0.058 against 0.494 at the former 10 Hz and 4 Hz). The
electrode drop is the previous full ``--fit`` (three rounds, cost 0.234); the drag coupling
and the electrode and PDC noise keep their defaults. The stage part's force exponent 0 (the
same for every press) comes from the spread fit."""


@dataclass(frozen=True)
class FlatSlideDraw:
    """Everything random and everything physical of one flat-slide trial, before the sensor.

    Splitting the draw from :func:`sense_flat_slide` lets a calibration re-run only the
    sensor model on the same trials (common random numbers).
    """

    obj: ObjectSpec
    hand: HandSensors
    n_frames: int
    n_pre: int
    force0_n: float
    speed_m_s: float
    orientation_rad: float
    location_mm: NDArray[np.float64]
    delta_t_k: float
    drift: Drift
    time_s: NDArray[np.float64]  # (n_pre + n_win,) PAC-rate time, 0 at touch-down
    velocity_m_s: NDArray[np.float64]
    stroke_length_m: float
    radii_mm: tuple[float, float]
    surface_pac: NDArray[np.float64]  # texture vibration and stick-slip ringing, counts
    texture_force_n: NDArray[np.float64]  # normal-force change from the coarse texture
    drag_white: NDArray[np.float64]  # unit white noise behind the drag fluctuation
    noise_white: NDArray[np.float64]  # (n_frames, 5, 44) unit white sensor noise
    joints: NDArray[np.float64]
    relaxation_scale: float = 1.0  # this trial's relaxation time over the sensor's
    experimental: fx.FlatSlideExperimental = fx.EXPERIMENTAL_OFF  # tried models (off)
    pitch_deg: float = 0.0  # the re-touch's pitch offset
    landing_force_n: float | None = None  # the landing's force (None: the press's)
    pdc_white: NDArray[np.float64] | None = None  # (n_frames,) unit PDC fluctuation
    stage_factor: float = 1.0  # the stroke's drive vibration (session, stroke) over nominal


def draw_flat_slide(
    obj: ObjectSpec,
    rng: np.random.Generator,
    config: SynthesisConfig = DEFAULT_CONFIG,
    resting: NDArray[np.float64] | None = None,
    *,
    force_spread: float = CONTACT_FORCE_SPREAD,
    relaxation_spread: float = RELAXATION_SPREAD,
    speed_spread: float = SPEED_SPREAD,
    experimental: fx.FlatSlideExperimental = fx.EXPERIMENTAL_OFF,
    session: fx.RecordingSession = fx.NO_SESSION,
) -> FlatSlideDraw:
    """Draw a trial's exploration and run the surface physics (no sensor constants).

    ``force_spread``, ``relaxation_spread`` and ``speed_spread`` are the relative SDs of
    the touch-down force, the log relaxation time and the stage speed (a calibration tries
    others on the same random numbers; the texture's grid follows the speed, so the draws
    after it do not stay the same); ``experimental`` the tried models (off by default) and
    ``session`` the recording session's press and stage factor (it draws no random numbers of
    its own)."""
    if not isinstance(rng, np.random.Generator):
        raise ConfigError(f"rng must be a numpy Generator, got {type(rng).__name__}")
    check_number("flat-slide force_spread", force_spread, 0.0, 0.5)
    check_number("flat-slide relaxation_spread", relaxation_spread, 0.0, 1.0)
    check_number("flat-slide speed_spread", speed_spread, 0.0, 0.3)
    hand = HandSensors.from_seed(config.hand_seed)
    f = FINGERS.index(SLIDING_FINGER)
    duration = float(rng.choice(DURATIONS_S, p=DURATION_WEIGHTS))
    n_frames = round(duration * FRAME_RATE_HZ)
    n_pre = round(PRE_ROLL_S * PAC_RATE_HZ)
    n_all = n_pre + n_frames * N_PAC
    force0 = CONTACT_FORCE_N * session.press_factor * float(
        np.clip(1.0 + force_spread * rng.standard_normal(), 0.4, 1.8))
    speed = SLIDE_SPEED_M_S * float(np.clip(rng.normal(1.0, speed_spread), 0.7, 1.3))
    orientation = float(rng.uniform(0.0, math.pi))
    location = np.array([rng.uniform(*CONTACT_ALONG_MM),
                         float(np.clip(rng.normal(0.0, CONTACT_LATERAL_STD_MM), -3.0, 3.0))])
    delta_t = float(rng.normal(*TEMPERATURE_DIFFERENCE_K))
    drift = start_drift(Drift.draw(rng, config.drift_scale), hand, resting)
    # motion: at rest during the pre-roll, then the stage accelerates and slides one way
    t = (np.arange(n_all) - n_pre) / PAC_RATE_HZ
    ramp = np.clip(t / ACCELERATION_S, 0.0, 1.0)
    jitter = 1.0 + SPEED_JITTER * smooth_noise(rng, n_all, PAC_RATE_HZ, 5.0)
    velocity = speed * ramp * ramp * (3.0 - 2.0 * ramp) * jitter
    position_m = np.cumsum(velocity) / PAC_RATE_HZ
    compliance = obj.compliance_mm_per_n
    radii = contact_radii_mm(obj.geometry, compliance, force0)
    texture, pickup = surface_pickup(
        obj, rng, position_m, velocity, speed, force0, math.cos(orientation), radii,
        float(hand.slip_resonance_hz[f]), patch_averaging=experimental.fine_patch_averaging,
    )
    drag_white = rng.standard_normal(n_all)
    noise_white = rng.standard_normal((n_frames, N_FINGERS, N_COLUMNS))
    joints = np.repeat(rest_posture()[None, :], n_frames, axis=0)
    joints = np.clip(joints + rng.normal(0.0, 0.002, joints.shape), JOINT_LOWER, JOINT_UPPER)
    # drawn last, so the other draws of a seed do not depend on it
    relaxation_scale = float(np.exp(np.clip(relaxation_spread * rng.standard_normal(),
                                            -1.2, 1.2)))
    pitch, landing, pdc_white = experimental.draw(rng, n_frames, CONTACT_FORCE_N)
    stage_factor = session.stage_factor * experimental.draw_stage_factor(rng)
    return FlatSlideDraw(
        obj=obj, hand=hand, n_frames=n_frames, n_pre=n_pre, force0_n=force0,
        speed_m_s=speed, orientation_rad=orientation, location_mm=location,
        delta_t_k=delta_t, drift=drift, time_s=t, velocity_m_s=velocity,
        stroke_length_m=float(position_m[-1] - position_m[n_pre]), radii_mm=radii,
        surface_pac=pickup,
        texture_force_n=contact_stiffness_n_per_mm(compliance) * texture.coarse_um * 1e-3,
        drag_white=drag_white, noise_white=noise_white, joints=joints,
        relaxation_scale=relaxation_scale, experimental=experimental, pitch_deg=pitch,
        landing_force_n=landing, pdc_white=pdc_white, stage_factor=stage_factor,
    )


def sense_flat_slide(
    draw: FlatSlideDraw,
    config: SynthesisConfig = DEFAULT_CONFIG,
    sensor: FlatSlideSensor = FLAT_SLIDE_SENSOR,
) -> Trial:
    """The frames a BioTac with these constants reads during the drawn trial."""
    obj, hand, n_frames, n_pre = draw.obj, draw.hand, draw.n_frames, draw.n_pre
    f = FINGERS.index(SLIDING_FINGER)
    # force: touch-down value relaxing under the fixed indentation (fingertip and sample
    # in series)
    tt = np.maximum(draw.time_s, 0.0)
    rigid = sensor.relaxed_fraction + (1.0 - sensor.relaxed_fraction) * np.exp(
        -tt / (sensor.relaxation_time_s * draw.relaxation_scale)
    )
    relax = held_indentation_force(rigid, sensor.skin_compliance_mm_per_n,
                                   obj.compliance_mm_per_n,
                                   sample_creep(tt, obj.creep_fraction))
    ex, texture_n = draw.experimental, draw.texture_force_n
    if ex.indentation_tilt_mrad > 0.0:  # the held indentation lost along the stroke
        left = fx.indentation_left(draw.velocity_m_s, draw.force0_n * (
            sensor.skin_compliance_mm_per_n + obj.compliance_mm_per_n), ex)
        relax, texture_n = relax * left, texture_n * (left > 0.0)
    force_t = draw.force0_n * relax
    if draw.landing_force_n is not None:
        force_t = fx.landing_blend(tt, draw.landing_force_n, force_t)
    # force fluctuation while sliding: friction's (material-dependent) and the stage's own
    # (the friction part follows the force on the sample; the stage part, the rig's own,
    # follows the fingertip's creep whatever the sample)
    drag = (
        draw.force0_n * (draw.velocity_m_s / draw.speed_m_s)
        * (sensor.drag_fluctuation * obj.friction.kinetic * (1.0 + obj.friction.stick_slip)
           * relax
           + fx.stage_share(sensor.stage_fluctuation * draw.stage_factor
                            * fx.stage_transmission(sensor.skin_compliance_mm_per_n,
                                                    obj.compliance_mm_per_n, ex),
               rigid, draw.force0_n, relax, ex)
           * (CONTACT_FORCE_N / draw.force0_n) ** (1.0 - sensor.stage_force_exponent))
        * unit_lowpass(draw.drag_white, sensor.drag_bandwidth_hz)
    )
    # the pickup's RMS follows the relaxing force as sqrt(F): texture vibration goes as
    # sqrt(F), slip impulses as F at a rate that goes as 1/F
    texture = sensor.vibration_gain * config.pac_gain * np.sqrt(relax) * draw.surface_pac
    if ex.texture_force_exponent != 0.5:
        texture = texture * (CONTACT_FORCE_N / draw.force0_n) ** (0.5 - ex.texture_force_exponent)
    raw_pac = (
        texture
        + PRESSURE_COUNTS_PER_N * texture_n
        + sensor.drag_counts_per_n * drag
    )
    sos = signal.butter(2, sensor.pac_band_hz, btype="bandpass", fs=PAC_RATE_HZ, output="sos")
    pac = signal.sosfilt(sos, raw_pac)[n_pre:]
    frame_force = (force_t + texture_n)[n_pre:].reshape(n_frames, N_PAC).mean(axis=1)
    drift = draw.drift
    levels = (hand.resting + drift.offset)[None, :, :] + (
        drift.frames(n_frames) - drift.offset[None]
    )
    levels[:, f, PAC] += pac.reshape(n_frames, N_PAC)
    centre = np.repeat(draw.location_mm[None, :], n_frames, axis=0)
    fluid = np.asarray(sensor.electrode_fluid_counts_per_n)
    if ex.pitch_spread_deg > 0.0:
        fluid = fluid * fx.electrode_pitch_gain(draw.pitch_deg, float(draw.location_mm[0]))
    levels[:, f, ELECTRODES] += (
        sensor.electrode_contact_gain
        * electrode_deltas(frame_force, centre, draw.radii_mm, draw.orientation_rad,
                           hand.electrode_gain[f])
        + frame_force[:, None] * fluid[None, :]
    )
    pdc = sensor.pdc_gain * pdc_delta(frame_force)
    if draw.pdc_white is not None:
        pdc = fx.pdc_fluctuation(pdc, draw.pdc_white, ex, FRAME_RATE_HZ)
    levels[:, f, PDC] += pdc
    heat = contact_factor(obj.thermal_effusivity, obj.surface.roughness_um)
    tdc, tac = thermal_deltas(heat, draw.delta_t_k, np.arange(n_frames) / FRAME_RATE_HZ)
    levels[:, f, TDC] += tdc
    levels[:, f, TAC] += tac
    noise = NOISE_STD.copy()
    noise[PAC] = sensor.pac_noise_counts
    noise[ELECTRODES] = sensor.electrode_noise_counts
    noise[PDC] = sensor.pdc_noise_counts
    levels += draw.noise_white * (noise * config.noise_scale)
    is_f = np.arange(N_FINGERS) == f
    params = TrialParameters(
        speed_m_s=np.where(is_f, draw.speed_m_s, 0.0),
        normal_force_n=np.where(is_f, draw.force0_n, 0.0),
        stroke_length_m=np.where(is_f, draw.stroke_length_m, 0.0),
        contact_location_mm=np.where(is_f[:, None], draw.location_mm[None, :], 0.0),
        orientation_rad=draw.orientation_rad,
        contact_angle_rad=np.where(is_f, draw.orientation_rad, 0.0),
        slide_direction_cos=np.where(is_f, math.cos(draw.orientation_rad), 1.0),
        temperature_difference_k=np.where(is_f, draw.delta_t_k, 0.0),
        contact_lead_s=np.zeros(N_FINGERS),
        drift=drift,
    )
    return Trial(
        object_name=obj.name,
        frames=quantise(levels),
        joint_positions=draw.joints,
        sliding_fingers=(SLIDING_FINGER,),
        holding_fingers=(),
        parameters=params,
    )


def generate_flat_slide_trial(
    obj: ObjectSpec,
    rng: np.random.Generator,
    config: SynthesisConfig = DEFAULT_CONFIG,
    *,
    resting: NDArray[np.float64] | None = None,
    sensor: FlatSlideSensor = FLAT_SLIDE_SENSOR,
    experimental: fx.FlatSlideExperimental = fx.EXPERIMENTAL_OFF,
    session: fx.RecordingSession = fx.NO_SESSION,
) -> Trial:
    """Simulate one flat-slide trial of ``obj`` (the window starts at touch-down).

    ``config`` gives the hand (``hand_seed``), noise and drift scales and the texture gain;
    its in-hand speed, force, stroke and duration settings do not apply here (the protocol
    fixes them, see the module constants). ``resting`` as in ``generate_trial``;
    ``experimental`` and ``session`` as in ``draw_flat_slide`` (off by default).
    """
    draw = draw_flat_slide(obj, rng, config, resting, experimental=experimental,
                           session=session)
    return sense_flat_slide(draw, config, sensor)


TrialGenerator = Callable[..., Trial]


def trial_generator(protocol: Protocol) -> TrialGenerator:
    """The trial generator of a library's protocol (``library.protocol``)."""
    if protocol == "flat_slide":
        return generate_flat_slide_trial
    return generate_trial


def longest_window_s(protocol: Protocol, config: SynthesisConfig) -> float:
    """The longest sliding window a trial of this protocol can have, in seconds."""
    if protocol == "flat_slide":
        return max(DURATIONS_S)
    return config.n_frames / FRAME_RATE_HZ
