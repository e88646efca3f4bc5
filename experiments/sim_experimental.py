"""Named sets of the flat-slide protocol's experimental options, for re-running their rows.

The models tried and not adopted (``biotac_driver_sim.flat_slide_experimental``,
``docs/simulator.md`` "What is left") are combined here as they were measured: each name
gives the sensor constants and the options ``python -m experiments.sim_vs_real
--experimental NAME`` simulates with. ``none`` is the shipped simulator.
"""

from __future__ import annotations

import dataclasses
import zlib
from typing import Final

import numpy as np
from biotac_driver_sim.flat_slide import FLAT_SLIDE_SENSOR, FlatSlideSensor
from biotac_driver_sim.flat_slide_experimental import (
    EXPERIMENTAL_OFF,
    NO_SESSION,
    FlatSlideExperimental,
    RecordingSession,
    draw_session,
)

SESSION_PRESS_SPREAD: Final[float] = 0.29
"""The session press's log SD, calibrated on the calibration half's blocks (``python -m
experiments.sim_sessions``, last line)."""
PITCH_SPREAD_DEG: Final[float] = 6.0
"""The re-touch pitch's SD in degrees, fitted on the electrodes' within-material spread."""
_PDC_SENSOR: Final[FlatSlideSensor] = dataclasses.replace(FLAT_SLIDE_SENSOR,
                                                          pdc_noise_counts=0.7)
_TILTED_FLUID: Final[tuple[float, ...]] = (
    440.0, 3.15, 37.0, 79.2, 57.4, 58.4, 2.28, 0.000159, 0.000144, 0.000126,
    691.0, 43.5, 60.0, 138.0, 113.0, 106.0, 1.66, 81.7, 106.0,
)
"""The electrodes' fluid responses re-set on the tilted stroke (``python -m
experiments.sim_tilt --tilts 2 --relaxed 0.5``)."""


PATCH_SENSOR: Final[FlatSlideSensor] = dataclasses.replace(
    FLAT_SLIDE_SENSOR, vibration_gain=5.5, pac_noise_counts=6.76)
"""The shipped constants with the noise/vibration split re-fitted on the fine roughness
averaged over the contact patch (``python -m experiments.sim_vs_real --fit-vibration
--experimental patch``: the calibration half, 6 trials per material, seed 0; cost 0.023,
flatness 0.530 against 0.529, slope 0.178 against 0.235)."""
STIFF_STAGE_LEVEL: Final[float] = 0.17
"""The stage level with the stage passed on through the contact's stiffness (``python -m
experiments.sim_texture --fit-stiffness``: the calibration half's pooled quartiles of the
18-141 Hz level, 20 trials per material, seed 0)."""
STIFF_SENSOR: Final[FlatSlideSensor] = FLAT_SLIDE_SENSOR.replace(
    stage_fluctuation=STIFF_STAGE_LEVEL)
"""The shipped constants with that stage level."""
STIFF_PATCH_SENSOR: Final[FlatSlideSensor] = dataclasses.replace(
    FLAT_SLIDE_SENSOR, stage_fluctuation=0.21, vibration_gain=8.0, pac_noise_counts=11.95)
"""The stiffness-coupled stage with the fine roughness averaged over the contact patch,
one round of fits on the calibration half (seed 0): the stage level 0.21 at the shipped
split (``python -m experiments.sim_texture --fit-stiffness --patch --per-material 20``:
cost 0.018 against 0.044 at 0.2 and 0.040 at 0.22), then the noise/vibration split
(``python -m experiments.sim_vs_real --fit-vibration --experimental stiffness-patch``:
gain 8, noise 11.95, cost 0.53, flatness 0.610 against 0.529, slope 0.091 against 0.235),
then the level again at that split (``--fit-stiffness --patch --vibration-gain 8
--pac-noise 11.95``: 0.21 again, cost 0.037)."""

THROUGH_STAGE_LEVEL: Final[float] = 0.8
"""The stage level with its vibration passed on through the sample (``python -m
experiments.sim_texture --fit-stiffness --exponent 0 --through --per-material 20``: the
calibration half's pooled quartiles of the 18-141 Hz level, seed 0; cost 0.56, of 0.28-1)."""
STIFF_THROUGH_LEVEL: Final[float] = 0.3
"""The same with the stage passed on through the contact's stiffness too (``--fit-stiffness
--through --per-material 20``: cost 0.34, of 0.17-0.35)."""
STIFF_THROUGH_SENSOR: Final[FlatSlideSensor] = FLAT_SLIDE_SENSOR.replace(
    stage_fluctuation=STIFF_THROUGH_LEVEL)
"""The shipped constants with that stage level."""
STIFF_THROUGH_PATCH_SENSOR: Final[FlatSlideSensor] = STIFF_PATCH_SENSOR.replace(
    stage_fluctuation=0.45)
"""The stiffness-coupled stage through the sample with the fine roughness averaged over the
contact patch, at that model's split (``--fit-stiffness --through --patch --vibration-gain 8
--pac-noise 11.95 --per-material 20``: cost 1.00, of 0.25-0.5)."""

SESSION_STAGE_SPREAD: Final[float] = 0.24
"""The session stage factor's log SD with the stiffness-coupled stage and the fine roughness
averaged over the contact patch (``python -m experiments.sim_texture --fit-session-stage
--model stiffness-session-patch --per-material 20``, seed 0: the calibration half's
between-material variance of the 18-141 Hz level, real 0.276 against 0.107 simulated,
topped up; 0.2406 also on ``stiffness-patch``)."""
PATCH_SESSION_STAGE_SPREAD: Final[float] = 0.2
"""The same with the patch averaging alone (``--model patch``: 0.197, simulated 0.188; with
the session press, ``--model session-patch-rig``, 0.2025, simulated 0.184)."""

PATCH_WIDE_STAGE_SPREAD: Final[float] = 0.49
"""The other reading of the same fit: all the calibration half's variance of the real level
about the simulated one taken for the session (``--model session-patch-rig``: 0.488)."""


STROKE_STAGE_SPREAD: Final[float] = 0.06
"""The stroke-to-stroke stage spread with the stiffness-coupled stage and the session press
(``python -m experiments.sim_vs_real --fit-trial-stage --experimental stiffness-session
--per-material 20``, seed 0: the calibration half's within-material CV of PAC RMS, median
0.091 against the real 0.093; 0.071 without it; cost 0.007, of 0-0.15)."""


def _options(*, pdc: bool = False, session: bool = False, pitch: bool = False,
             stage_half_n: float = 0.0, texture_force_exponent: float = 0.5,
             stage_lag_s: float = 0.0, indentation_tilt_mrad: float = 0.0,
             stiffness: bool = False, patch: bool = False,
             through: bool = False, stage_spread: float = 0.0,
             stroke_spread: float = 0.0) -> FlatSlideExperimental:
    """The options of one measured combination (each model with its measured values)."""
    return FlatSlideExperimental(
        session_press_spread=SESSION_PRESS_SPREAD if session else 0.0,
        session_stage_spread=stage_spread,
        pitch_spread_deg=PITCH_SPREAD_DEG if pitch else 0.0,
        pdc_fluctuation=0.08 if pdc else 0.0, pdc_fluctuation_hz=10.0, landing_force=pdc,
        stage_half_n=stage_half_n, texture_force_exponent=texture_force_exponent,
        stage_lag_s=stage_lag_s, indentation_tilt_mrad=indentation_tilt_mrad,
        stage_stiffness_exponent=1.0 / 3.0 if stiffness else 0.0,
        fine_patch_averaging=patch, stage_through_sample=through,
        trial_stage_spread=stroke_spread,
    )


EXPERIMENTS: Final[dict[str, tuple[FlatSlideSensor, FlatSlideExperimental]]] = {
    "none": (FLAT_SLIDE_SENSOR, EXPERIMENTAL_OFF),
    "session": (FLAT_SLIDE_SENSOR, _options(session=True)),
    "pitch": (FLAT_SLIDE_SENSOR, _options(pitch=True)),
    "pitch-session": (FLAT_SLIDE_SENSOR, _options(session=True, pitch=True)),
    "pdc": (_PDC_SENSOR, _options(pdc=True)),
    "round5": (_PDC_SENSOR, _options(pdc=True, session=True, pitch=True)),
    "composite": (
        dataclasses.replace(_PDC_SENSOR, stage_fluctuation=0.156, stage_force_exponent=0.6),
        _options(pdc=True, session=True, pitch=True, stage_half_n=0.03,
                 texture_force_exponent=0.0),
    ),
    "lagged": (
        dataclasses.replace(_PDC_SENSOR, stage_fluctuation=0.146, stage_force_exponent=0.6),
        _options(pdc=True, session=True, pitch=True, stage_half_n=0.07,
                 texture_force_exponent=0.0, stage_lag_s=1.5),
    ),
    "tilted": (
        dataclasses.replace(_PDC_SENSOR, stage_fluctuation=0.136, stage_force_exponent=0.6,
                            relaxed_fraction=0.5, pdc_gain=1.056,
                            electrode_fluid_counts_per_n=_TILTED_FLUID),
        _options(pdc=True, session=True, pitch=True, stage_half_n=0.03,
                 texture_force_exponent=0.0, indentation_tilt_mrad=2.0),
    ),
    "stiffness": (STIFF_SENSOR, _options(stiffness=True)),
    "stiffness-session": (STIFF_SENSOR, _options(stiffness=True, session=True)),
    "stiffness-session-stroke": (
        STIFF_SENSOR, _options(stiffness=True, session=True, stroke_spread=STROKE_STAGE_SPREAD)),
    "patch": (PATCH_SENSOR, _options(patch=True)),
    "stiffness-patch": (
        STIFF_PATCH_SENSOR, _options(stiffness=True, patch=True)),
    "stiffness-session-patch": (
        STIFF_PATCH_SENSOR, _options(stiffness=True, session=True, patch=True)),
    "through": (dataclasses.replace(FLAT_SLIDE_SENSOR, stage_fluctuation=THROUGH_STAGE_LEVEL),
                _options(through=True)),
    "stiffness-through": (STIFF_THROUGH_SENSOR, _options(stiffness=True, through=True)),
    "stiffness-session-through": (
        STIFF_THROUGH_SENSOR, _options(stiffness=True, session=True, through=True)),
    "stiffness-through-patch": (
        STIFF_THROUGH_PATCH_SENSOR, _options(stiffness=True, through=True, patch=True)),
    "patch-rig": (PATCH_SENSOR, _options(patch=True, stage_spread=PATCH_SESSION_STAGE_SPREAD)),
    "session-patch": (PATCH_SENSOR, _options(session=True, patch=True)),
    "session-patch-rig": (PATCH_SENSOR, _options(session=True, patch=True,
                                                 stage_spread=PATCH_SESSION_STAGE_SPREAD)),
    "session-patch-wide-rig": (PATCH_SENSOR, _options(session=True, patch=True,
                                                      stage_spread=PATCH_WIDE_STAGE_SPREAD)),
    "stiffness-patch-rig": (
        STIFF_PATCH_SENSOR, _options(stiffness=True, patch=True,
                                     stage_spread=SESSION_STAGE_SPREAD)),
    "stiffness-session-patch-rig": (
        STIFF_PATCH_SENSOR, _options(stiffness=True, session=True, patch=True,
                                     stage_spread=SESSION_STAGE_SPREAD)),
}
"""``session``, ``pitch``, ``pitch-session``: the recording-session and re-touch rounds;
``pdc``: the PDC model (floor 0.7 counts, fluctuation 0.08 at 10 Hz, the landing's force);
``round5``: the PDC model with pitch and session; ``composite``: round 5 with the
contact-coupled stage (F_half 0.03 N, level 0.156, exponent 0.6) and a texture pickup
independent of the press (β 0); ``lagged``: the composite with the contact's transmission
following the force 1.5 s late (F_half 0.07 N, level 0.146; ``python -m
experiments.sim_pac_time --fit``); ``tilted``: the composite on a surface sloping 2 mrad
away from the travel, the fingertip's relaxed fraction 0.5, PDC gain, fluid responses and
stage level 0.136 re-set (``python -m experiments.sim_tilt``); ``stiffness``: the stage
passed on through the contact's stiffness, ``∝ (F/F0)^(1/3)`` (Hertz), level 0.17 re-fitted;
``stiffness-session``: that with the session press; ``stiffness-session-stroke``: that
with a stage factor per stroke (``trial_stage_spread`` 0.06); ``patch``: the fine
roughness averaged over the contact patch (``fine_patch_averaging``), the noise/vibration
split re-fitted;
``stiffness-patch`` and ``stiffness-session-patch``: the stiffness-coupled stage (and the
session press) with it, its stage level and split re-fitted; ``through``,
``stiffness-through``, ``stiffness-session-through``, ``stiffness-through-patch``: the
stage's vibration passed on through the sample (``stage_through_sample``), alone, with the
stiffness-coupled stage (and the session press, or the patch averaging), its level
re-fitted; ``session-patch``: the patch averaging with the session press;
``patch-rig``, ``session-patch-rig``, ``session-patch-wide-rig``, ``stiffness-patch-rig``,
``stiffness-session-patch-rig``: the patch models (with the session press, the stiffness
stage) with the recording session's stage factor (``session_stage_spread``)."""


def material_session(name: str, seed: int, options: FlatSlideExperimental
                     ) -> RecordingSession:
    """The recording session of one simulated material's trials at ``seed``: drawn from its
    own random numbers (the material's name and the seed), so the trials' draws do not
    change with it and the comparison and the learning runs share it; none when off."""
    if options.session_press_spread == 0.0 and options.session_stage_spread == 0.0:
        return NO_SESSION
    rng = np.random.default_rng(np.random.SeedSequence([seed, zlib.crc32(name.encode()), 13]))
    return draw_session(rng, options.session_press_spread, options.session_stage_spread)
