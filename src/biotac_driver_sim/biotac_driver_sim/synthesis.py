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

from biotac_driver_sim.config import SynthesisConfig
from biotac_driver_sim.contact import (
    contact_centre_track,
    contact_radii_mm,
    contact_stiffness_n_per_mm,
    electrode_deltas,
    path_force_change_n,
    pdc_delta,
)
from biotac_driver_sim.errors import ConfigError
from biotac_driver_sim.kinematics import (
    grasp_posture,
    joint_trajectory,
    smooth_noise,
    stroke_motion,
)
from biotac_driver_sim.layout import (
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
from biotac_driver_sim.objects import ObjectSpec
from biotac_driver_sim.sensor import Drift, HandSensors, add_noise, pac_bandpass, quantise
from biotac_driver_sim.texture import sample_texture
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
CONTACT_ALONG_MM: Final[tuple[float, float]] = (8.0, 16.0)
CONTACT_LATERAL_STD_MM: Final[float] = 1.8
CONTACT_LATERAL_MAX_MM: Final[float] = 4.0


@dataclass(frozen=True)
class TrialParameters:
    """The per-trial exploration parameters, per finger in FINGERS order.

    Holding fingers have speed and stroke length 0. ``contact_location_mm`` is (5, 2):
    distance from the tip apex along the pad and lateral arc offset.
    ``slide_direction_cos`` is the cosine between each sliding finger's direction and
    the object's texture axis (what anisotropic textures respond to).
    """

    speed_m_s: NDArray[np.float64]
    normal_force_n: NDArray[np.float64]
    stroke_length_m: NDArray[np.float64]
    contact_location_mm: NDArray[np.float64]
    orientation_rad: float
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
    n_frames = config.n_frames
    n_win = n_frames * N_PAC
    n_pre = round(PRE_ROLL_S * PAC_RATE_HZ)
    n_all = n_pre + n_win

    sliding = tuple(int(i) for i in np.sort(rng.choice(N_FINGERS, config.n_sliding, False)))
    holding = tuple(i for i in range(N_FINGERS) if i not in sliding)
    orientation = float(rng.uniform(0.0, math.pi))
    base_speed = float(rng.uniform(*config.speed_range_m_s))
    base_stroke = float(rng.uniform(*config.stroke_length_range_m))

    speed = np.zeros(N_FINGERS)
    stroke = np.zeros(N_FINGERS)
    force = np.zeros(N_FINGERS)
    direction_cos = np.ones(N_FINGERS)
    for f in range(N_FINGERS):
        if f in sliding:
            speed[f] = base_speed * max(rng.normal(1.0, SPEED_SPREAD), 0.5)
            stroke[f] = base_stroke * max(rng.normal(1.0, STROKE_SPREAD), 0.5)
            force[f] = rng.uniform(*config.sliding_force_range_n)
            direction_cos[f] = math.cos(orientation + rng.normal(0.0, SLIDE_DIRECTION_SPREAD_RAD))
        else:
            force[f] = rng.uniform(*config.holding_force_range_n)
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
    patch_angle = orientation + rng.normal(0.0, SLIDE_DIRECTION_SPREAD_RAD, N_FINGERS)
    delta_t = rng.normal(*TEMPERATURE_DIFFERENCE_K, N_FINGERS)
    lead = np.where(
        np.isin(np.arange(N_FINGERS), sliding),
        rng.uniform(*SLIDING_CONTACT_LEAD_S, N_FINGERS),
        rng.uniform(*HOLDING_CONTACT_LEAD_S, N_FINGERS),
    )
    drift = Drift.draw(rng, config.drift_scale)
    if resting is None:
        start_levels = hand.resting + drift.offset
    else:
        start_levels = np.asarray(resting, dtype=np.float64)
        if start_levels.shape != (N_FINGERS, N_COLUMNS) or not np.all(np.isfinite(start_levels)):
            raise ConfigError(
                f"resting must be finite with shape (5, 44), got shape {start_levels.shape}"
            )
        drift = Drift(offset=start_levels - hand.resting, change=drift.change)

    compliance = obj.compliance_mm_per_n
    stiffness = contact_stiffness_n_per_mm(compliance)
    radii = [contact_radii_mm(obj.geometry, compliance, float(force[f])) for f in range(N_FINGERS)]
    raw_pac = np.zeros((N_FINGERS, n_all))
    force_t = np.repeat(force[:, None], n_all, axis=1)
    position = np.zeros((N_FINGERS, n_all))
    velocity = np.zeros((N_FINGERS, n_all))
    vibration_sum = np.zeros(n_all)
    for f in range(N_FINGERS):
        ripple = force[f] * GRIP_RIPPLE * smooth_noise(rng, n_all, PAC_RATE_HZ, 5.0)
        force_t[f] += ripple
        raw_pac[f] += PRESSURE_COUNTS_PER_N * ripple
    for f in sliding:
        x, v = stroke_motion(rng, n_win, PAC_RATE_HZ, float(speed[f]), float(stroke[f]))
        position[f, n_pre:] = x
        velocity[f, n_pre:] = v
        texture = sample_texture(
            obj.surface,
            position[f] * 1000.0,
            rng,
            direction_cos=float(direction_cos[f]),
            contact_radius_mm=0.5 * (radii[f][0] + radii[f][1]),
            compliance_mm_per_n=compliance,
            dx_mm=speed[f] * 1000.0 / (2.0 * PAC_RATE_HZ),
        )
        texture_force = stiffness * texture.coarse_um * 1e-3 + path_force_change_n(
            obj.geometry, compliance, float(patch_angle[f]), position[f] * 1000.0
        )
        force_t[f] += texture_force
        vib = texture_vibration(texture.fine_um, velocity[f], float(force[f]), compliance)
        slips = ring(
            slip_impulses(rng, velocity[f], PAC_RATE_HZ, float(force[f]), obj.friction, compliance),
            float(hand.slip_resonance_hz[f]),
            PAC_RATE_HZ,
        )
        surface_pac = config.pac_gain * (vib + slips)
        vibration_sum += surface_pac
        raw_pac[f] += surface_pac + PRESSURE_COUNTS_PER_N * texture_force
    friction_force = sum(obj.friction.kinetic * force[f] * velocity[f] / speed[f] for f in sliding)
    transmitted = TRANSMISSION_RIGID * compliance_transmission(compliance) ** 2
    for f in holding:
        reaction = GRIP_REACTION * friction_force / len(holding)
        force_t[f] += reaction
        raw_pac[f] += transmitted * vibration_sum / len(sliding) + PRESSURE_COUNTS_PER_N * reaction

    pac = pac_bandpass(raw_pac)[:, n_pre:]
    levels = start_levels[None, :, :] + drift.frames(n_frames) - drift.offset[None]
    levels[:, :, PAC] += pac.reshape(N_FINGERS, n_frames, N_PAC).transpose(1, 0, 2)
    frame_force = force_t[:, n_pre:].reshape(N_FINGERS, n_frames, N_PAC).mean(axis=2)
    frame_velocity = velocity[:, n_pre:].reshape(N_FINGERS, n_frames, N_PAC).mean(axis=2)
    frame_position = position[:, n_pre:].reshape(N_FINGERS, n_frames, N_PAC).mean(axis=2)
    t_frames = np.arange(n_frames) / FRAME_RATE_HZ
    heat = contact_factor(obj.thermal_effusivity, obj.surface.roughness_um)
    for f in range(N_FINGERS):
        centre = contact_centre_track(
            location[f], frame_force[f], frame_velocity[f], frame_position[f] * 1000.0,
            obj.friction.kinetic,
        )
        levels[:, f, ELECTRODES] += electrode_deltas(
            frame_force[f], centre, radii[f], float(patch_angle[f]), hand.electrode_gain[f]
        )
        levels[:, f, PDC] += pdc_delta(frame_force[f])
        tdc, tac = thermal_deltas(heat, float(delta_t[f]), lead[f] + t_frames)
        levels[:, f, TDC] += tdc
        levels[:, f, TAC] += tac
    add_noise(levels, rng, config.noise_scale)
    frames = quantise(levels)

    base = grasp_posture(obj.geometry.grasp_width_mm, sliding, rng)
    joints = joint_trajectory(base, frame_position.T, sliding, rng)
    return Trial(
        object_name=obj.name,
        frames=frames,
        joint_positions=joints,
        sliding_fingers=tuple(FINGERS[i] for i in sliding),
        holding_fingers=tuple(FINGERS[i] for i in holding),
        parameters=TrialParameters(
            speed_m_s=speed,
            normal_force_n=force,
            stroke_length_m=stroke,
            contact_location_mm=location,
            orientation_rad=orientation,
            slide_direction_cos=direction_cos,
            temperature_difference_k=delta_t,
            contact_lead_s=lead,
            drift=drift,
        ),
    )
