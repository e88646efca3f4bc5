"""Whole exploration trials: two fingers slide over an object while three hold it.

``generate_trial`` draws what a real trial varies (which fingers slide, speed, normal
forces, stroke length, contact locations, object orientation, finger temperature,
sensor drift) from the caller's generator, then runs the physics modules for all five
fingers and the sensor model. The result is deterministic given the generator state.
The window is the sliding phase only (the features see exactly this); contact was made
shortly before it starts, which the thermal and filter states account for.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Final

import numpy as np
from numpy.typing import NDArray
from tactile_common.layout import (
    ELECTRODES,
    FINGERS,
    FRAME_RATE_HZ,
    N_COLUMNS,
    N_FINGERS,
    N_PAC,
    PAC,
    PAC_RATE_HZ,
    PDC,
    TAC,
    TDC,
)

from biotac_driver_sim.config import SynthesisConfig
from biotac_driver_sim.contact import (
    contact_centre_track,
    contact_radii_mm,
    contact_stiffness_n_per_mm,
    electrode_deltas,
    path_force_change_n,
    pdc_delta,
    skin_shear,
)
from biotac_driver_sim.errors import ConfigError
from biotac_driver_sim.kinematics import (
    grasp_posture,
    joint_trajectory,
    smooth_noise,
    stroke_motion,
)
from biotac_driver_sim.objects import ObjectSpec
from biotac_driver_sim.sensor import Drift, HandSensors, add_noise, pac_bandpass, quantise
from biotac_driver_sim.texture import PathTexture, sample_texture
from biotac_driver_sim.thermal import contact_factor, thermal_deltas
from biotac_driver_sim.vibration import (
    PRESSURE_COUNTS_PER_N,
    TRANSMISSION_RIGID,
    compliance_transmission,
    ring,
    slip_impulses,
    texture_vibration,
)

PRE_ROLL_S: Final[float] = 0.1
"""Static contact simulated before the window so the PAC filter starts settled."""
SLIDING_CONTACT_LEAD_S: Final[tuple[float, float]] = (0.1, 0.3)
HOLDING_CONTACT_LEAD_S: Final[tuple[float, float]] = (0.6, 1.5)
GRIP_RIPPLE: Final[float] = 0.01
"""Relative normal-force ripple of the finger force control (a few Hz)."""
GRIP_REACTION: Final[float] = 0.02
"""Share of the sliding fingers' friction force that reaches the holding fingers as a
change of their normal force (the object is pushed a little along the stroke)."""
TEMPERATURE_DIFFERENCE_K: Final[tuple[float, float]] = (10.0, 1.5)
SLIDE_DIRECTION_SPREAD_RAD: Final[float] = 0.15
SPEED_SPREAD: Final[float] = 0.05
STROKE_SPREAD: Final[float] = 0.05
CONTACT_ALONG_MM: Final[tuple[float, float]] = (7.0, 17.0)
CONTACT_LATERAL_STD_MM: Final[float] = 2.5
CONTACT_LATERAL_MAX_MM: Final[float] = 5.0


@dataclass(frozen=True)
class TrialParameters:
    """The per-trial exploration parameters, per finger in FINGERS order.

    Holding fingers have speed and stroke length 0. ``contact_location_mm`` is (5, 2):
    distance from the tip apex along the pad and lateral arc offset.
    ``slide_direction_cos`` is the cosine between each sliding finger's direction and
    the object's texture axis (what anisotropic textures respond to), 1 for holding
    fingers; ``contact_angle_rad`` is that angle per finger (object orientation plus a
    small per-finger spread), which also turns the patch of cylinders and edges.
    """

    speed_m_s: NDArray[np.float64]
    normal_force_n: NDArray[np.float64]
    stroke_length_m: NDArray[np.float64]
    contact_location_mm: NDArray[np.float64]
    orientation_rad: float
    contact_angle_rad: NDArray[np.float64]
    slide_direction_cos: NDArray[np.float64]
    temperature_difference_k: NDArray[np.float64]
    contact_lead_s: NDArray[np.float64]
    drift: Drift


@dataclass(frozen=True)
class Trial:
    """One simulated exploration trial.

    ``frames`` int16 (n_frames, 5, 44) in the shared column layout for all five
    fingers; ``joint_positions`` (n_frames, 24) radians in JOINTS order.
    """

    object_name: str
    frames: NDArray[np.int16]
    joint_positions: NDArray[np.float64]
    sliding_fingers: tuple[str, ...]
    holding_fingers: tuple[str, ...]
    parameters: TrialParameters

    @property
    def n_frames(self) -> int:
        """Number of 100 Hz frames."""
        return int(self.frames.shape[0])

    @property
    def duration_s(self) -> float:
        """Length of the sliding window in seconds."""
        return self.n_frames / FRAME_RATE_HZ


DEFAULT_CONFIG: Final[SynthesisConfig] = SynthesisConfig()


def generate_trial(
    obj: ObjectSpec,
    rng: np.random.Generator,
    config: SynthesisConfig = DEFAULT_CONFIG,
    *,
    resting: NDArray[np.float64] | None = None,
) -> Trial:
    """Simulate one trial of exploring ``obj``.

    ``resting`` (5, 44) replaces the hand's baselines plus a freshly drawn drift offset
    as the levels the window starts from (the stream uses it to stay continuous with
    its resting frames); the within-window drift change is drawn either way.
    """
    if not isinstance(rng, np.random.Generator):
        raise ConfigError(f"rng must be a numpy Generator, got {type(rng).__name__}")
    hand = HandSensors.from_seed(config.hand_seed)
    sliding, params = _draw_parameters(rng, config, hand, resting)
    signals = _contact_signals(obj, params, sliding, hand, rng, config)
    levels = _sensor_levels(obj, params, hand, signals, config.n_frames)
    add_noise(levels, rng, config.noise_scale)
    frames = quantise(levels)
    base = grasp_posture(obj.geometry.grasp_width_mm, sliding, rng)
    joints = joint_trajectory(base, signals.frame_position_m.T, sliding, rng)
    holding = tuple(i for i in range(N_FINGERS) if i not in sliding)
    return Trial(
        object_name=obj.name,
        frames=frames,
        joint_positions=joints,
        sliding_fingers=tuple(FINGERS[i] for i in sliding),
        holding_fingers=tuple(FINGERS[i] for i in holding),
        parameters=params,
    )


def _draw_parameters(
    rng: np.random.Generator,
    config: SynthesisConfig,
    hand: HandSensors,
    resting: NDArray[np.float64] | None,
) -> tuple[tuple[int, ...], TrialParameters]:
    """Everything a real trial varies, drawn from the trial's generator."""
    sliding = tuple(int(i) for i in np.sort(rng.choice(N_FINGERS, config.n_sliding, False)))
    is_sliding = np.isin(np.arange(N_FINGERS), sliding)
    orientation = float(rng.uniform(0.0, math.pi))
    base_speed = float(rng.uniform(*config.speed_range_m_s))
    base_stroke = float(rng.uniform(*config.stroke_length_range_m))
    speed = np.where(
        is_sliding, base_speed * np.maximum(rng.normal(1.0, SPEED_SPREAD, N_FINGERS), 0.5), 0.0
    )
    stroke = np.where(
        is_sliding, base_stroke * np.maximum(rng.normal(1.0, STROKE_SPREAD, N_FINGERS), 0.5), 0.0
    )
    force = np.where(
        is_sliding,
        rng.uniform(*config.sliding_force_range_n, N_FINGERS),
        rng.uniform(*config.holding_force_range_n, N_FINGERS),
    )
    contact_angle = orientation + rng.normal(0.0, SLIDE_DIRECTION_SPREAD_RAD, N_FINGERS)
    location = np.column_stack(
        [
            rng.uniform(*CONTACT_ALONG_MM, N_FINGERS),
            np.clip(
                rng.normal(0.0, CONTACT_LATERAL_STD_MM, N_FINGERS),
                -CONTACT_LATERAL_MAX_MM,
                CONTACT_LATERAL_MAX_MM,
            ),
        ]
    )
    delta_t = rng.normal(*TEMPERATURE_DIFFERENCE_K, N_FINGERS)
    lead = np.where(
        is_sliding,
        rng.uniform(*SLIDING_CONTACT_LEAD_S, N_FINGERS),
        rng.uniform(*HOLDING_CONTACT_LEAD_S, N_FINGERS),
    )
    drift = start_drift(Drift.draw(rng, config.drift_scale), hand, resting)
    return sliding, TrialParameters(
        speed_m_s=speed,
        normal_force_n=force,
        stroke_length_m=stroke,
        contact_location_mm=location,
        orientation_rad=orientation,
        contact_angle_rad=contact_angle,
        slide_direction_cos=np.where(is_sliding, np.cos(contact_angle), 1.0),
        temperature_difference_k=delta_t,
        contact_lead_s=lead,
        drift=drift,
    )


def start_drift(
    drift: Drift, hand: HandSensors, resting: NDArray[np.float64] | None
) -> Drift:
    """The trial's drift, its offset replaced so the window starts from ``resting`` (5, 44)
    when given (the stream's current levels); the within-window change is kept."""
    if resting is None:
        return drift
    start = np.asarray(resting, dtype=np.float64)
    if start.shape != (N_FINGERS, N_COLUMNS) or not np.all(np.isfinite(start)):
        raise ConfigError(f"resting must be finite with shape (5, 44), got shape {start.shape}")
    return Drift(offset=start - hand.resting, change=drift.change)


@dataclass(frozen=True)
class _Signals:
    """Physical signals at the PAC rate reduced to what the sensor model needs."""

    raw_pac: NDArray[np.float64]  # (5, n_pre + n_win) counts before the band-pass
    frame_force_n: NDArray[np.float64]  # (5, n_frames)
    frame_shear: NDArray[np.float64]  # (5, n_frames) in [-1, 1]
    frame_position_m: NDArray[np.float64]  # (5, n_frames) along the stroke path
    n_pre: int


def surface_pickup(
    obj: ObjectSpec,
    rng: np.random.Generator,
    position_m: NDArray[np.float64],
    velocity_m_s: NDArray[np.float64],
    speed_m_s: float,
    force_n: float,
    direction_cos: float,
    radii_mm: tuple[float, float],
    resonance_hz: float,
    *,
    patch_averaging: bool = False,
) -> tuple[PathTexture, NDArray[np.float64]]:
    """The surface under a sliding fingertip and the vibration it picks up (texture
    vibration plus stick-slip ringing, counts before any PAC gain); both protocols use it.
    ``patch_averaging`` as in ``sample_texture`` (an experimental flat-slide option)."""
    compliance = obj.compliance_mm_per_n
    texture = sample_texture(
        obj.surface,
        position_m * 1000.0,
        rng,
        direction_cos=direction_cos,
        contact_radius_mm=0.5 * (radii_mm[0] + radii_mm[1]),
        compliance_mm_per_n=compliance,
        dx_mm=speed_m_s * 1000.0 / (2.0 * PAC_RATE_HZ),
        patch_averaging=patch_averaging,
    )
    vib = texture_vibration(texture.fine_um, velocity_m_s, force_n, compliance)
    slips = ring(
        slip_impulses(rng, velocity_m_s, PAC_RATE_HZ, force_n, obj.friction, compliance),
        resonance_hz,
        PAC_RATE_HZ,
    )
    return texture, vib + slips


def _contact_signals(
    obj: ObjectSpec,
    params: TrialParameters,
    sliding: tuple[int, ...],
    hand: HandSensors,
    rng: np.random.Generator,
    config: SynthesisConfig,
) -> _Signals:
    """Normal force, skin shear, stroke position and PAC sources of all five fingers."""
    n_frames = config.n_frames
    n_win = n_frames * N_PAC
    n_pre = round(PRE_ROLL_S * PAC_RATE_HZ)
    n_all = n_pre + n_win
    holding = [i for i in range(N_FINGERS) if i not in sliding]
    force = params.normal_force_n
    compliance = obj.compliance_mm_per_n
    stiffness = contact_stiffness_n_per_mm(compliance)
    raw_pac = np.zeros((N_FINGERS, n_all))
    force_t = np.repeat(force[:, None], n_all, axis=1)
    position = np.zeros((N_FINGERS, n_all))
    shear = np.zeros((N_FINGERS, n_all))
    vibration_sum = np.zeros(n_all)
    for f in range(N_FINGERS):
        ripple = force[f] * GRIP_RIPPLE * smooth_noise(rng, n_all, PAC_RATE_HZ, 5.0)
        force_t[f] += ripple
        raw_pac[f] += PRESSURE_COUNTS_PER_N * ripple
    for f in sliding:
        speed = float(params.speed_m_s[f])
        x, v = stroke_motion(rng, n_win, PAC_RATE_HZ, speed, float(params.stroke_length_m[f]))
        velocity = np.concatenate([np.zeros(n_pre), v])
        position[f, n_pre:] = x
        shear[f] = skin_shear(position[f] * 1000.0)
        radii = contact_radii_mm(obj.geometry, compliance, float(force[f]))
        texture, pickup = surface_pickup(
            obj, rng, position[f], velocity, speed, float(force[f]),
            float(params.slide_direction_cos[f]), radii, float(hand.slip_resonance_hz[f]),
        )
        texture_force = stiffness * texture.coarse_um * 1e-3 + path_force_change_n(
            obj.geometry, compliance, float(params.contact_angle_rad[f]), position[f] * 1000.0
        )
        force_t[f] += texture_force
        surface_pac = config.pac_gain * pickup
        vibration_sum += surface_pac
        raw_pac[f] += surface_pac + PRESSURE_COUNTS_PER_N * texture_force
    friction_force = sum(obj.friction.kinetic * force[f] * shear[f] for f in sliding)
    transmitted = TRANSMISSION_RIGID * compliance_transmission(compliance) ** 2
    for f in holding:
        reaction = GRIP_REACTION * friction_force / len(holding)
        force_t[f] += reaction
        raw_pac[f] += transmitted * vibration_sum / len(sliding) + PRESSURE_COUNTS_PER_N * reaction

    def per_frame(x: NDArray[np.float64]) -> NDArray[np.float64]:
        out: NDArray[np.float64] = x[:, n_pre:].reshape(N_FINGERS, n_frames, N_PAC).mean(axis=2)
        return out

    return _Signals(
        raw_pac=raw_pac,
        frame_force_n=per_frame(force_t),
        frame_shear=per_frame(shear),
        frame_position_m=per_frame(position),
        n_pre=n_pre,
    )


def _sensor_levels(
    obj: ObjectSpec,
    params: TrialParameters,
    hand: HandSensors,
    signals: _Signals,
    n_frames: int,
) -> NDArray[np.float64]:
    """(n_frames, 5, 44) noiseless readings: resting levels, drift and contact changes."""
    start = hand.resting + params.drift.offset
    levels = start[None, :, :] + (params.drift.frames(n_frames) - params.drift.offset[None])
    pac = pac_bandpass(signals.raw_pac)[:, signals.n_pre :]
    levels[:, :, PAC] += pac.reshape(N_FINGERS, n_frames, N_PAC).transpose(1, 0, 2)
    t_frames = np.arange(n_frames) / FRAME_RATE_HZ
    heat = contact_factor(obj.thermal_effusivity, obj.surface.roughness_um)
    compliance = obj.compliance_mm_per_n
    for f in range(N_FINGERS):
        force = signals.frame_force_n[f]
        centre = contact_centre_track(
            params.contact_location_mm[f], force, signals.frame_shear[f],
            signals.frame_position_m[f] * 1000.0, obj.friction.kinetic,
        )
        radii = contact_radii_mm(obj.geometry, compliance, float(params.normal_force_n[f]))
        levels[:, f, ELECTRODES] += electrode_deltas(
            force, centre, radii, float(params.contact_angle_rad[f]), hand.electrode_gain[f]
        )
        levels[:, f, PDC] += pdc_delta(force)
        tdc, tac = thermal_deltas(
            heat, float(params.temperature_difference_k[f]), params.contact_lead_s[f] + t_frames
        )
        levels[:, f, TDC] += tdc
        levels[:, f, TAC] += tac
    return levels
