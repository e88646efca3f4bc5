"""The flat-slide protocol's experimental options: off they change nothing, on each changes
what it models and nothing else, and every option is validated."""

from __future__ import annotations

import dataclasses
import hashlib

import numpy as np
import pytest
from biotac_driver_sim.errors import ConfigError
from biotac_driver_sim.flat_slide import (
    FLAT_SLIDE_SENSOR,
    draw_flat_slide,
    generate_flat_slide_trial,
    sense_flat_slide,
)
from biotac_driver_sim.flat_slide_experimental import (
    EXPERIMENTAL_OFF,
    NO_SESSION,
    FlatSlideExperimental,
    RecordingSession,
    draw_session,
    indentation_left,
    stage_share,
    stage_transmission,
)
from biotac_driver_sim.objects import materials_library
from tactile_common.layout import ELECTRODES, FRAME_RATE_HZ, PAC, PDC, TAC, TDC

CHECKSUM_MATERIALS = ("Cork", "Metal", "Foam", "Cotton")
FLAT_SLIDE_CHECKSUM = "da3e831f44e31cf92ed14c750227270bd240759050796aad8c4676e9234b656e"
"""sha256 of frames and joints of one default flat-slide trial of each of
CHECKSUM_MATERIALS (seed 2000 + index), taken before the experimental options were added:
with them off the protocol must not change."""
F = 0  # the touching finger (ff)


def _digest(trials: list) -> str:
    digest = hashlib.sha256()
    for trial in trials:
        digest.update(trial.frames.tobytes())
        digest.update(trial.joint_positions.tobytes())
    return digest.hexdigest()


def test_defaults_reproduce_the_flat_slide_bit_for_bit():
    library = materials_library()
    for kwargs in ({}, {"experimental": EXPERIMENTAL_OFF, "session": NO_SESSION}):
        trials = [generate_flat_slide_trial(library[n], np.random.default_rng(2000 + i),
                                            **kwargs)
                  for i, n in enumerate(CHECKSUM_MATERIALS)]
        assert _digest(trials) == FLAT_SLIDE_CHECKSUM


@pytest.mark.parametrize(("field", "value"), [
    ("session_press_spread", -0.1), ("session_press_spread", 1.5),
    ("pitch_spread_deg", 16.0), ("pdc_fluctuation", 0.3), ("pdc_fluctuation_hz", 0.5),
    ("pdc_fluctuation_hz", 60.0), ("stage_half_n", 0.001), ("stage_half_n", 2.0),
    ("texture_force_exponent", 1.2), ("pitch_spread_deg", float("nan")),
    ("stage_lag_s", 0.01), ("stage_lag_s", 6.0), ("indentation_tilt_mrad", -1.0),
    ("indentation_tilt_mrad", 12.0), ("stage_stiffness_exponent", -0.1),
    ("stage_stiffness_exponent", 1.5), ("session_stage_spread", -0.1),
    ("session_stage_spread", 0.8), ("trial_stage_spread", -0.01),
    ("trial_stage_spread", 0.6),
])
def test_each_option_is_checked_against_its_physical_range(field, value):
    with pytest.raises(ConfigError, match=field):
        FlatSlideExperimental(**{field: value})


def test_flags_sessions_and_their_spread_are_checked():
    with pytest.raises(ConfigError, match="landing_force must be a bool"):
        FlatSlideExperimental(landing_force=1)  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="press_factor"):
        RecordingSession(press_factor=3.0)
    with pytest.raises(ConfigError, match="press_spread"):
        draw_session(np.random.default_rng(0), 1.5)
    assert draw_session(np.random.default_rng(0), 0.0) == NO_SESSION
    with pytest.raises(ConfigError, match="needs stage_half_n"):
        FlatSlideExperimental(stage_lag_s=1.0)
    with pytest.raises(ConfigError, match="two laws of the same transmission"):
        FlatSlideExperimental(stage_half_n=0.03, stage_stiffness_exponent=1 / 3)


def _pair(name: str, experimental: FlatSlideExperimental, seed: int = 3,
          session: RecordingSession = NO_SESSION):
    """The same trial's draw (in the same ``session``) off and with ``experimental``."""
    obj = materials_library()[name]
    off = draw_flat_slide(obj, np.random.default_rng(seed), session=session)
    on = draw_flat_slide(obj, np.random.default_rng(seed), experimental=experimental,
                         session=session)
    return off, on


def _frames(off, on, sensor=FLAT_SLIDE_SENSOR):
    """The frames of both draws with ``sensor``."""
    return sense_flat_slide(off, sensor=sensor).frames, sense_flat_slide(on, sensor=sensor).frames


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(np.array_equal(a, b))


def _late_over_early(frames: np.ndarray) -> float:
    """PAC's SD over the trial's last third over that of its first (from the 10th frame)."""
    pac = frames[:, F, PAC].astype(float)
    third = pac.shape[0] // 3
    return float(np.std(pac[-third:]) / np.std(pac[10:third]))


def test_session_press_scales_the_touch_down_force_and_off_changes_nothing():
    cork = materials_library()["Cork"]
    off = draw_flat_slide(cork, np.random.default_rng(3))
    on = draw_flat_slide(cork, np.random.default_rng(3), session=RecordingSession(1.5))
    assert on.force0_n == pytest.approx(1.5 * off.force0_n, rel=1e-12)
    # the draws before the surface's (whose slips depend on the force) stay
    assert on.speed_m_s == off.speed_m_s and on.orientation_rad == off.orientation_rad
    assert _same(on.location_mm, off.location_mm) and on.delta_t_k == off.delta_t_k
    a, b = sense_flat_slide(off), sense_flat_slide(on)
    assert np.median(b.frames[:, F, PDC] - a.frames[:, F, PDC]) > 5.0
    same = draw_flat_slide(cork, np.random.default_rng(3), session=NO_SESSION)
    assert _same(sense_flat_slide(same).frames, a.frames)


def test_session_stage_factor_scales_the_stage_part_only_and_keeps_press_sessions():
    # a press-only session is the same draw with the stage spread's option added at 0
    for seed in range(5):
        press = draw_session(np.random.default_rng(seed), 0.29)
        both = draw_session(np.random.default_rng(seed), 0.29, 0.24)
        assert both.press_factor == press.press_factor and press.stage_factor == 1.0
    factors = [draw_session(np.random.default_rng(s), 0.0, 0.24).stage_factor
               for s in range(200)]
    assert np.std(np.log(factors)) == pytest.approx(0.24, rel=0.15)
    with pytest.raises(ConfigError, match="stage_factor"):
        RecordingSession(stage_factor=5.0)
    with pytest.raises(ConfigError, match="stage_spread"):
        draw_session(np.random.default_rng(0), 0.0, 0.7)
    metal = materials_library()["Metal"]
    off = draw_flat_slide(metal, np.random.default_rng(3))
    on = draw_flat_slide(metal, np.random.default_rng(3),
                         session=RecordingSession(stage_factor=2.0))
    assert on.stage_factor == 2.0 and on.force0_n == off.force0_n
    a, b = _frames(off, on)
    for column in (PDC, TDC, TAC, ELECTRODES):
        assert _same(a[:, F, column], b[:, F, column])
    # Metal's PAC is mostly the stage's (low frequencies): twice the ripple, about twice
    # the PAC RMS, while its sample-to-sample steps (the high band: texture, noise) hardly move
    pac_a, pac_b = (x[10:, F, PAC].astype(float).ravel() for x in (a, b))
    assert 1.7 < np.std(pac_b) / np.std(pac_a) < 2.05
    assert np.std(np.diff(pac_b)) / np.std(np.diff(pac_a)) < 1.2
    quiet = sense_flat_slide(off, sensor=FLAT_SLIDE_SENSOR.replace(stage_fluctuation=0.0))
    none = sense_flat_slide(on, sensor=FLAT_SLIDE_SENSOR.replace(stage_fluctuation=0.0))
    assert _same(quiet.frames, none.frames)  # without a stage part the factor does nothing


def test_stroke_stage_factor_scales_each_strokes_stage_part_only():
    metal = materials_library()["Metal"]
    session = RecordingSession(stage_factor=1.5)
    off, on = _pair("Metal", FlatSlideExperimental(trial_stage_spread=0.2), session=session)
    assert off.stage_factor == 1.5 and on.stage_factor != 1.5
    assert on.force0_n == off.force0_n and _same(on.drag_white, off.drag_white)
    a, b = _frames(off, on)
    for column in (PDC, TDC, TAC, ELECTRODES):
        assert _same(a[:, F, column], b[:, F, column])
    ratio = on.stage_factor / off.stage_factor  # Metal's PAC is mostly the stage part's
    pac_a, pac_b = (x[10:, F, PAC].astype(float).ravel() for x in (a, b))
    assert np.std(pac_b) / np.std(pac_a) == pytest.approx(ratio, rel=0.15)
    rng = np.random.default_rng(0)
    options = FlatSlideExperimental(trial_stage_spread=0.2)
    factors = [draw_flat_slide(metal, rng, experimental=options).stage_factor
               for _ in range(150)]
    assert np.std(np.log(factors)) == pytest.approx(0.2, rel=0.2)
    assert len(set(factors)) == len(factors)  # a factor per stroke, not per session


def test_pitch_changes_the_electrodes_only():
    off, on = _pair("Wood hard", FlatSlideExperimental(pitch_spread_deg=6.0))
    assert on.pitch_deg != 0.0 and off.pitch_deg == 0.0
    a, b = _frames(off, on)
    for column in (PAC, PDC, TDC, TAC):
        assert _same(a[:, F, column], b[:, F, column])
    assert not _same(a[:, F, ELECTRODES], b[:, F, ELECTRODES])
    at_zero = dataclasses.replace(on, pitch_deg=0.0)
    assert _same(sense_flat_slide(at_zero).frames, a)


def test_pdc_fluctuation_changes_pdc_only_and_grows_with_the_press():
    options = FlatSlideExperimental(pdc_fluctuation=0.08)
    sensor = FLAT_SLIDE_SENSOR.replace(pdc_noise_counts=0.2)
    rough = []
    for factor in (1.0, 1.8):
        session = RecordingSession(press_factor=factor)
        off, on = _pair("Foam", options, session=session)
        a, b = _frames(off, on, sensor)
        assert _same(a[:, F, PAC], b[:, F, PAC])
        assert _same(a[:, F, ELECTRODES], b[:, F, ELECTRODES])
        change = (b[:, F, PDC] - a[:, F, PDC]).astype(float)
        rough.append(float(np.std(change)))
    assert 1.0 < rough[0] < rough[1]


def test_landing_force_sets_the_first_tenth_of_a_second_only():
    options = FlatSlideExperimental(landing_force=True)
    _, on = _pair("Metal", options)
    assert on.landing_force_n is not None and 0.07 < on.landing_force_n < 0.31
    high = sense_flat_slide(dataclasses.replace(on, landing_force_n=2.0 * on.force0_n))
    low = sense_flat_slide(dataclasses.replace(on, landing_force_n=0.5 * on.force0_n))
    pdc_high, pdc_low = high.frames[:, F, PDC].astype(float), low.frames[:, F, PDC].astype(float)
    assert pdc_high[0] - pdc_low[0] > 10.0
    late = int(0.5 * FRAME_RATE_HZ)
    assert np.max(np.abs(pdc_high[late:] - pdc_low[late:])) <= 1.0


def test_contact_coupled_stage_keeps_the_stage_part_on_a_sample_that_holds_the_press():
    """On a foam the force on the sample relaxes far less than the fingertip's creep, so
    the stage part passed on as F/(F + F_half) stays larger late in the trial."""
    sensor = FLAT_SLIDE_SENSOR.replace(vibration_gain=0.05)
    off, on = _pair("Foam", FlatSlideExperimental(stage_half_n=0.03))
    a, b = _frames(off, on, sensor)
    assert _late_over_early(b) > 1.5 * _late_over_early(a)
    assert _same(a[:, F, PDC], b[:, F, PDC])


def test_texture_exponent_zero_makes_the_texture_pickup_independent_of_the_press():
    """β 0 scales the texture part by (F_nominal/F0)^0.5, undoing its √F0; 0.5 is today's."""
    sensor = FLAT_SLIDE_SENSOR.replace(stage_fluctuation=0.0, pac_noise_counts=0.5,
                                     vibration_gain=20.0)
    session = RecordingSession(press_factor=2.0)
    off, on = _pair("Cork", FlatSlideExperimental(texture_force_exponent=0.0),
                    session=session)
    a, b = _frames(off, on, sensor)
    expected = (0.15 / off.force0_n) ** 0.5
    ratio = np.std(b[:, F, PAC].astype(float)) / np.std(a[:, F, PAC].astype(float))
    assert ratio == pytest.approx(expected, rel=0.1) and expected < 0.85
    assert _same(a[:, F, PDC], b[:, F, PDC])
    half = dataclasses.replace(on, experimental=FlatSlideExperimental())
    assert _same(sense_flat_slide(half, sensor=sensor).frames, a)


def test_lagging_contact_holds_the_stage_part_while_the_force_relaxes_and_nothing_else():
    """On Cork the force relaxes to a few per cent within seconds; the transmission that
    follows it 1 s late keeps the stage part longer (more PAC in 1-3 s), ends near the
    same, and changes no other channel; lag 0 is the contact-coupled stage bit for bit."""
    sensor = FLAT_SLIDE_SENSOR.replace(vibration_gain=0.05)
    base = FlatSlideExperimental(stage_half_n=0.03)
    _, on = _pair("Cork", base)
    lagged = dataclasses.replace(on, experimental=dataclasses.replace(base, stage_lag_s=1.0))
    a = sense_flat_slide(on, sensor=sensor).frames
    b = sense_flat_slide(lagged, sensor=sensor).frames
    zero = dataclasses.replace(on, experimental=dataclasses.replace(base, stage_lag_s=0.0))
    assert _same(sense_flat_slide(zero, sensor=sensor).frames, a)

    def pac_std(frames: np.ndarray, t0: float, t1: float) -> float:
        return float(np.std(frames[int(t0 * FRAME_RATE_HZ):int(t1 * FRAME_RATE_HZ), F, PAC]
                            .astype(float)))

    assert pac_std(b, 2.0, 4.0) > 1.08 * pac_std(a, 2.0, 4.0)
    assert pac_std(b, 0.1, 0.5) == pytest.approx(pac_std(a, 0.1, 0.5), rel=0.05)
    others = np.ones(a.shape[2], dtype=bool)
    others[PAC] = False
    assert _same(a[:, :, others], b[:, :, others])


def test_lagged_transmission_follows_a_force_step_with_its_time_constant():
    """The force on the sample halves at once: the transmission without the lag drops at
    once, with a 1 s lag it has gone 1 - 1/e of the way after 1 s."""
    rate = 2200.0
    relax = np.where(np.arange(int(3 * rate)) < rate, 1.0, 0.5)
    rigid = np.ones_like(relax)
    half = 0.03

    def share(lag: float) -> np.ndarray:
        return stage_share(1.0, rigid, 0.15, relax,
                           FlatSlideExperimental(stage_half_n=half, stage_lag_s=lag))

    low = (0.075 / (0.075 + half)) / (0.15 / (0.15 + half))
    assert share(0.0)[int(rate) + 1] == pytest.approx(low)
    lagged = share(1.0)
    assert lagged[int(rate) - 1] == pytest.approx(1.0)
    force = 0.15 * (0.5 + 0.5 * np.exp(-1.0))
    expected = (force / (force + half)) / (0.15 / (0.15 + half))
    assert lagged[int(2 * rate)] == pytest.approx(expected, rel=1e-3)


def test_tilted_stroke_lifts_off_a_hard_sample_and_barely_moves_a_foam():
    """3 mrad over 12 cm is 0.36 mm: more than Cork's held indentation (0.15 N over 1.3
    mm/N, about 0.2 mm), so its PDC is gone by the last second; Foam (4 mm/N) keeps about
    half of its press. The PDC over the first 0.3 s hardly moves."""
    from biotac_driver_sim.config import SynthesisConfig

    still = SynthesisConfig(drift_scale=0.0, noise_scale=0.0)  # PDC is the press alone
    tilt = FlatSlideExperimental(indentation_tilt_mrad=3.0)
    late = slice(-int(FRAME_RATE_HZ), None)
    early = slice(5, int(0.3 * FRAME_RATE_HZ))
    for name, low, high in (("Cork", -0.05, 0.05), ("Foam", 0.35, 0.7)):
        obj = materials_library()[name]
        off = draw_flat_slide(obj, np.random.default_rng(3), still)
        on = draw_flat_slide(obj, np.random.default_rng(3), still, experimental=tilt)
        rest = float(off.hand.resting[F, PDC] + off.drift.offset[F, PDC])
        pa, pb = (sense_flat_slide(d, still).frames[:, F, PDC].astype(float) - rest
                  for d in (off, on))
        assert low < np.mean(pb[late]) / np.mean(pa[late]) < high
        assert name != "Cork" or np.ptp(pb[late]) == 0.0  # lifted off: no texture force
        assert np.mean(pb[early]) == pytest.approx(np.mean(pa[early]), rel=0.1)


def test_indentation_left_falls_with_the_travel_and_stops_at_lift_off():
    velocity = np.full(22000, 0.015)  # 15 mm/s for 10 s at 2.2 kHz
    left = indentation_left(velocity, 0.2, FlatSlideExperimental(indentation_tilt_mrad=2.0))
    # 0.2 mm lost after 100 mm of travel (6.67 s), halfway after 3.33 s
    assert left[int(3.333 * 2200)] == pytest.approx(0.5, abs=1e-3)
    assert left[int(7.0 * 2200)] == 0.0 and np.all(np.diff(left) <= 0.0)


def test_stiffness_coupled_stage_follows_the_cube_root_of_the_force_and_nothing_else():
    """On Metal the force falls to a few per cent of the touch-down one: the stage part
    through the contact's stiffness, (F/F0)^(1/3), stays far larger late in the trial than
    the fingertip's creep; it draws nothing, so every other channel is the same, and the
    share itself is the cube root of the force."""
    sensor = FLAT_SLIDE_SENSOR.replace(vibration_gain=0.05)
    off, on = _pair("Metal", FlatSlideExperimental(stage_stiffness_exponent=1 / 3))
    a, b = _frames(off, on, sensor)
    assert _late_over_early(b) > 2.0 * _late_over_early(a)
    others = np.ones(a.shape[2], dtype=bool)
    others[PAC] = False
    assert _same(a[:, :, others], b[:, :, others])
    relax = np.array([1.0, 0.5, 0.125, 0.0])
    share = stage_share(0.2, np.ones(4), 0.15, relax,
                        FlatSlideExperimental(stage_stiffness_exponent=1 / 3))
    np.testing.assert_allclose(share, 0.2 * np.array([1.0, 0.5 ** (1 / 3), 0.5, 0.0]))


def test_patch_averaging_lowers_the_broadband_pickup_more_on_a_larger_patch():
    """Across the slide the patch averages a roughness much finer than itself: its RMS
    falls about as sqrt(1.2·L/a) and further on a larger patch, while a component whose
    period is long against the patch passes nearly whole and a short one is averaged out."""
    from biotac_driver_sim.objects import Surface, TextureComponent
    from biotac_driver_sim.texture import (
        across_patch_transfer,
        broadband_patch_factor,
        sample_texture,
    )

    # far inside the roughness band (0.05-100 per mm) the asymptotic law holds
    assert broadband_patch_factor(2.0, 0.02, 0.5) == pytest.approx(np.sqrt(1.2 * 0.02 / 0.5),
                                                                   rel=0.06)
    small, large = broadband_patch_factor(2.0, 0.1, 2.0), broadband_patch_factor(2.0, 0.1, 4.0)
    assert large < 0.75 * small < 0.75 * broadband_patch_factor(2.0, 0.3, 2.0)
    assert broadband_patch_factor(2.0, 0.1, 0.01) == pytest.approx(1.0, abs=0.03)
    assert across_patch_transfer(np.array([0.0]))[0] == 1.0
    x = np.linspace(0.0, 120.0, 40000)
    kwargs = {"direction_cos": 1.0, "compliance_mm_per_n": 0.0, "dx_mm": 0.003}

    def rms(surface: Surface, radius: float, patch: bool) -> float:
        texture = sample_texture(surface, x, np.random.default_rng(5), patch_averaging=patch,
                                 contact_radius_mm=radius, **kwargs)
        return float(np.std(texture.fine_um))

    rough = Surface(components=(), roughness_um=20.0, spectral_slope=2.0,
                    correlation_length_mm=0.1, anisotropy=0.0, patchiness=0.0)
    point = rms(rough, 2.0, False)
    assert rms(rough, 2.0, True) == pytest.approx(small * point, rel=1e-6)
    assert rms(rough, 4.0, True) < 0.75 * rms(rough, 2.0, True)
    assert rms(rough, 4.0, False) == point  # the point pickup does not see the patch
    for period, low, high in ((20.0, 0.9, 1.0), (0.4, 0.0, 0.05)):
        wave = Surface(components=(TextureComponent(period_mm=period, amplitude_um=10.0),),
                       roughness_um=0.0, spectral_slope=2.0, correlation_length_mm=0.1,
                       anisotropy=0.0, patchiness=0.0)
        ratio = rms(wave, 3.0, True) / rms(wave, 3.0, False)
        assert low <= ratio <= high


def test_patch_averaging_changes_pac_only_and_quiets_a_rough_sample():
    """On Cork (30 µm, correlation 0.3 mm, a 2.3 mm patch) the averaged fine roughness
    lowers PAC; it draws nothing, so every other channel is the same."""
    off, on = _pair("Cork", FlatSlideExperimental(fine_patch_averaging=True))
    a, b = _frames(off, on)
    assert np.std(b[10:, F, PAC].astype(float)) < 0.8 * np.std(a[10:, F, PAC].astype(float))
    others = np.ones(a.shape[2], dtype=bool)
    others[PAC] = False
    assert _same(a[:, :, others], b[:, :, others])
    with pytest.raises(ConfigError, match="fine_patch_averaging must be a bool"):
        FlatSlideExperimental(fine_patch_averaging=1)  # type: ignore[arg-type]


def test_stage_through_the_sample_leaves_a_rigid_sample_and_quiets_a_soft_one():
    """The platform's displacement ripple reaches the fingertip through sample and skin in
    series: on Metal (0.005 mm/N) the stage part is all but the rigid one, on Sponge soft
    (6 mm/N) a seventh of it, PAC falling with it down to the noise; it draws nothing, so
    every other channel is the same."""
    on_options = FlatSlideExperimental(stage_through_sample=True)
    assert stage_transmission(1.0, 6.0, on_options) == pytest.approx(1.0 / 7.0)
    assert stage_transmission(1.0, 0.0, on_options) == 1.0
    assert stage_transmission(1.0, 6.0, EXPERIMENTAL_OFF) == 1.0
    sensor = FLAT_SLIDE_SENSOR.replace(vibration_gain=0.05)
    ratios = {}
    for name in ("Metal", "Sponge soft"):
        off, on = _pair(name, on_options)
        a, b = _frames(off, on, sensor)
        ratios[name] = np.std(b[10:, F, PAC].astype(float)) / np.std(a[10:, F, PAC].astype(float))
        others = np.ones(a.shape[2], dtype=bool)
        others[PAC] = False
        assert _same(a[:, :, others], b[:, :, others])
    assert ratios["Metal"] == pytest.approx(1.0, abs=0.02)
    assert ratios["Sponge soft"] < 0.35
    with pytest.raises(ConfigError, match="stage_through_sample must be a bool"):
        FlatSlideExperimental(stage_through_sample=1)  # type: ignore[arg-type]
