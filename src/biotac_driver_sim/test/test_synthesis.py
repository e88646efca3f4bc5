"""Trial synthesis: layout, determinism, sensor realism and the physics of each channel."""

from __future__ import annotations

import numpy as np
import pytest
from biotac_driver_sim.contact import electrode_deltas, pdc_delta, skin_shear
from biotac_driver_sim.errors import ConfigError
from biotac_driver_sim.kinematics import JOINT_LOWER, JOINT_UPPER
from biotac_driver_sim.sensor import HandSensors
from biotac_driver_sim.synthesis import generate_trial
from tactile_common.layout import ADC_MAX, ELECTRODES, FINGERS, PAC, PAC_RATE_HZ, PDC, TDC

from biotac_driver_sim.config import SynthesisConfig

SHORT = SynthesisConfig(sliding_duration_s=1.0)


def dominant_frequency(pac: np.ndarray, low_hz: float = 12.0) -> float:
    """Frequency of the largest peak of the PAC spectrum above ``low_hz``."""
    x = pac.astype(float) - pac.mean()
    spectrum = np.abs(np.fft.rfft(x * np.hanning(x.size))) ** 2
    freqs = np.fft.rfftfreq(x.size, 1.0 / PAC_RATE_HZ)
    band = freqs > low_hz
    return float(freqs[band][np.argmax(spectrum[band])])


def finger_pac(trial, finger: str) -> np.ndarray:
    return trial.frames[:, FINGERS.index(finger), PAC].ravel()


def test_trial_layout_and_partition(library):
    trial = generate_trial(library["rough ball"], np.random.default_rng(0))
    assert trial.frames.shape == (300, 5, 44)
    assert trial.frames.dtype == np.int16
    assert trial.joint_positions.shape == (300, 24)
    assert len(trial.sliding_fingers) == 2
    assert len(trial.holding_fingers) == 3
    assert set(trial.sliding_fingers) | set(trial.holding_fingers) == set(FINGERS)
    assert trial.duration_s == pytest.approx(3.0)
    p = trial.parameters
    for f in FINGERS:
        i = FINGERS.index(f)
        assert (p.speed_m_s[i] > 0) == (f in trial.sliding_fingers)
        assert p.normal_force_n[i] > 0
    assert np.all(trial.joint_positions >= JOINT_LOWER - 1e-12)
    assert np.all(trial.joint_positions <= JOINT_UPPER + 1e-12)


def test_same_seed_same_trial_different_seed_differs(library):
    obj = library["orange"]
    a = generate_trial(obj, np.random.default_rng(42), SHORT)
    b = generate_trial(obj, np.random.default_rng(42), SHORT)
    c = generate_trial(obj, np.random.default_rng(43), SHORT)
    np.testing.assert_array_equal(a.frames, b.frames)
    np.testing.assert_array_equal(a.joint_positions, b.joint_positions)
    assert a.sliding_fingers == b.sliding_fingers
    assert not np.array_equal(a.frames, c.frames)


def test_every_trial_varies_the_exploration(library):
    obj = library["apple"]
    trials = [generate_trial(obj, np.random.default_rng(s), SHORT) for s in range(12)]
    assert len({t.sliding_fingers for t in trials}) > 3
    for attr in ("speed_m_s", "normal_force_n", "stroke_length_m", "contact_location_mm"):
        values = np.array([getattr(t.parameters, attr).ravel() for t in trials])
        assert np.ptp(values, axis=0).max() > 0, attr
    assert np.ptp([t.parameters.orientation_rad for t in trials]) > 1.0
    assert np.ptp([t.parameters.drift.offset[0, PDC] for t in trials]) > 5.0


@pytest.mark.parametrize("speed", [0.01, 0.02, 0.04, 0.08])
def test_dominant_pac_frequency_tracks_speed_over_period(make_object, speed):
    period_mm = 0.25
    obj = make_object()
    config = SynthesisConfig(speed_range_m_s=(speed, speed))
    for seed in range(2):
        trial = generate_trial(obj, np.random.default_rng(seed), config)
        for finger in trial.sliding_fingers:
            v = trial.parameters.speed_m_s[FINGERS.index(finger)]
            expected = v / (period_mm * 1e-3)
            measured = dominant_frequency(finger_pac(trial, finger))
            assert measured == pytest.approx(expected, rel=0.05)


def test_anisotropic_grating_period_stretches_with_orientation(make_object):
    obj = make_object(surface__anisotropy=1.0)
    config = SynthesisConfig(speed_range_m_s=(0.04, 0.04))
    checked = 0
    for seed in range(12):
        trial = generate_trial(obj, np.random.default_rng(seed), config)
        finger = trial.sliding_fingers[0]
        i = FINGERS.index(finger)
        cos = abs(trial.parameters.slide_direction_cos[i])
        expected = trial.parameters.speed_m_s[i] * cos / 0.25e-3
        if expected < 40.0:
            continue
        assert dominant_frequency(finger_pac(trial, finger)) == pytest.approx(expected, rel=0.05)
        checked += 1
    assert checked >= 3


def test_resting_levels_are_realistic_and_sensor_specific():
    hand = HandSensors.from_seed(0)
    assert np.all(np.abs(hand.resting[:, PAC] - 2048) < 100)
    assert np.all((hand.resting[:, ELECTRODES] >= 2000) & (hand.resting[:, ELECTRODES] <= 3300))
    assert np.all(np.abs(hand.resting[:, PDC] - 2500) < 600)
    assert np.ptp(hand.resting[:, ELECTRODES]) > 500
    assert not np.array_equal(hand.resting, HandSensors.from_seed(1).resting)


def test_twelve_bit_range_and_clipping(library):
    loud = SHORT.replace(pac_gain=100.0)
    trial = generate_trial(library["pine-apple ball"], np.random.default_rng(1), loud)
    assert trial.frames.min() >= 0
    assert trial.frames.max() <= ADC_MAX
    pac = trial.frames[:, :, PAC]
    assert (pac == ADC_MAX).any()
    assert (pac == 0).any()
    quiet = generate_trial(library["apple"], np.random.default_rng(1), SHORT)
    assert quiet.frames.min() > 0
    assert quiet.frames.max() < ADC_MAX


def test_sliding_fingers_vibrate_holding_fingers_stay_static(library):
    trial = generate_trial(library["rough ball"], np.random.default_rng(3))
    sliding = [finger_pac(trial, f).std() for f in trial.sliding_fingers]
    holding = [finger_pac(trial, f).std() for f in trial.holding_fingers]
    assert min(sliding) > 5 * max(holding)


def test_rougher_texture_and_higher_speed_give_more_vibration(make_object):
    def pac_power(obj, speed):
        config = SHORT.replace(speed_range_m_s=(speed, speed))
        trial = generate_trial(obj, np.random.default_rng(5), config)
        return np.mean([finger_pac(trial, f).var() for f in trial.sliding_fingers])

    smooth = make_object(surface__components=[], surface__roughness_um=2.0)
    rough = make_object(surface__components=[], surface__roughness_um=20.0)
    assert pac_power(rough, 0.02) > 10 * pac_power(smooth, 0.02)
    assert pac_power(rough, 0.04) > pac_power(rough, 0.015)


def test_stick_slip_adds_transients(make_object):
    config = SHORT.replace(speed_range_m_s=(0.02, 0.02))
    smooth = {"surface__components": [], "surface__roughness_um": 0.5}
    slick = make_object(**smooth)
    sticky = make_object(**smooth, friction__static=1.2, friction__kinetic=0.6,
                         friction__stick_slip=1.0)
    power = [
        np.mean([finger_pac(t, f).var() for f in t.sliding_fingers])
        for t in (generate_trial(o, np.random.default_rng(2), config) for o in (slick, sticky))
    ]
    assert power[1] > 4 * power[0]


def test_electrodes_drop_under_contact_and_pdc_rises_with_force(library):
    hand = HandSensors.from_seed(0)
    trial = generate_trial(library["apple"], np.random.default_rng(4), SHORT.replace(drift_scale=0))
    for finger in FINGERS:
        i = FINGERS.index(finger)
        delta = trial.frames[:, i, ELECTRODES].mean(0) - hand.resting[i, ELECTRODES]
        assert delta.min() < -100, finger
        assert trial.frames[:, i, PDC].mean() - hand.resting[i, PDC] > 50
    force = np.linspace(0.0, 4.0, 81)
    rise = pdc_delta(force)
    assert np.all(np.diff(rise) > 0)
    slope_low = (rise[2] - rise[0]) / (force[2] - force[0])
    slope_high = (rise[-1] - rise[-3]) / (force[-1] - force[-3])
    assert slope_high < 0.05 * slope_low
    assert rise[40] > 0.9 * rise[-1]


def test_electrode_drop_is_largest_nearest_the_contact():
    gains = np.ones(19)
    centre = np.array([[17.8, 0.0]])
    drop = electrode_deltas(np.array([1.0]), centre, (3.0, 3.0), 0.0, gains)[0]
    assert np.argmin(drop) == 17  # E18 sits on the pad centre line, 17.8 mm from the tip
    far = electrode_deltas(np.array([1.0]), np.array([[1.7, 0.0]]), (3.0, 3.0), 0.0, gains)[0]
    assert far[17] > drop[17] + 200
    assert np.argmin(far) == 6  # E7, at the tip


def test_metal_draws_more_heat_than_foam(make_object):
    config = SHORT.replace(drift_scale=0.0, noise_scale=0.0)
    hand = HandSensors.from_seed(0)

    def tdc_drop(effusivity):
        obj = make_object(thermal_effusivity=effusivity)
        trial = generate_trial(obj, np.random.default_rng(9), config)
        return float(np.mean(hand.resting[:, TDC] - trial.frames[-1, :, TDC]))

    assert tdc_drop(14000) > 3 * tdc_drop(50)
    assert tdc_drop(14000) > 3


def test_object_physics_stays_while_trial_parameters_vary(library):
    """Within an object, signals vary; between rough and smooth objects the gap is larger."""
    def log_power(name, seed):
        trial = generate_trial(library[name], np.random.default_rng(seed), SHORT)
        return np.mean([np.log(finger_pac(trial, f).var()) for f in trial.sliding_fingers])

    rough = [log_power("rough ball", s) for s in range(8)]
    smooth = [log_power("red ball", s) for s in range(8)]
    assert np.std(rough) > 0.02
    assert np.std(smooth) > 0.02
    assert min(rough) > max(smooth)


def test_config_validation():
    with pytest.raises(ConfigError, match="sliding_duration_s"):
        SynthesisConfig(sliding_duration_s=0.0)
    with pytest.raises(ConfigError, match="speed_range_m_s"):
        SynthesisConfig(speed_range_m_s=(0.03, 0.01))
    with pytest.raises(ConfigError, match="n_sliding"):
        SynthesisConfig(n_sliding=5)
    with pytest.raises(ConfigError, match="noise_scale must be a number"):
        SynthesisConfig(noise_scale="loud")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="unknown synthesis setting"):
        SynthesisConfig.from_mapping({"speed": 1})
    parsed = SynthesisConfig.from_mapping({"speed_range_m_s": [0.01, 0.02]})
    assert parsed.speed_range_m_s == (0.01, 0.02)
    with pytest.raises(ConfigError, match="rng must be a numpy Generator"):
        generate_trial(None, 0)  # type: ignore[arg-type]


def test_skin_shear_builds_up_after_each_reversal():
    x = np.concatenate([np.zeros(2), np.linspace(0.5, 5.0, 10), np.linspace(4.5, 1.0, 8)])
    shear = skin_shear(x)
    assert shear[0] == 0.0
    assert shear[3] == 1.0  # saturated after SHEAR_TRAVEL_MM of sliding
    assert shear[12] == pytest.approx(0.5)  # 0.5 mm back from the turning point
    assert shear[-1] == -1.0
    np.testing.assert_array_equal(skin_shear(-x), -shear)
    assert not skin_shear(np.full(5, 2.0)).any()


def test_joints_hold_three_fingers_flexed_and_move_the_sliding_two(library):
    from biotac_driver_sim.kinematics import rest_posture
    from tactile_common.layout import JOINTS

    trial = generate_trial(library["apple"], np.random.default_rng(8))
    q = trial.joint_positions
    rest = rest_posture()
    for finger in FINGERS[:4]:
        j3 = JOINTS.index(f"{finger.upper()}J3")
        assert q[:, j3].mean() - rest[j3] > 0.2  # closed on the object
        if finger in trial.sliding_fingers:
            assert np.ptp(q[:, j3]) > 0.05  # strokes back and forth
        else:
            assert np.ptp(q[:, j3]) < 0.02  # holds still
