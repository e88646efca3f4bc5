"""The dataset's exploration protocol (flat slide), the 20-material library and its
calibration, and that the default in-hand protocol is untouched."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest
from biotac_driver_sim.errors import ConfigError, ObjectLibraryError
from biotac_driver_sim.flat_slide import (
    FLAT_SLIDE_SENSOR,
    PHYSICAL_RANGES,
    FlatSlideSensor,
    generate_flat_slide_trial,
    trial_generator,
)
from biotac_driver_sim.objects import library_from_mapping, materials_library, shipped_library
from biotac_driver_sim.sensor import HandSensors
from biotac_driver_sim.stream import ExplorationScheduler
from biotac_driver_sim.synthesis import DEFAULT_CONFIG, generate_trial
from tactile_common.layout import ELECTRODES, FINGERS, PAC, PDC

from biotac_driver_sim import contact, flat_slide

DATASET_MATERIALS = (
    "Carpet net", "Cotton", "Bath towel", "Leather fake", "Polypropileno", "Felt",
    "Soft material 2", "Paper 2", "Polypropileno smooth", "Polypropylene thin",
    "Soft material 1", "Cork", "Eva", "Paper 1", "Fiber board", "Wood hard", "Styrofoam",
    "Sponge soft", "Foam", "Metal",
)
IN_HAND_CHECKSUM = "0ea42b639db79fb43e6db6dad1be8cb6ee8181f51fc1a0e078f9974f79649578"
"""sha256 of frames and joints of one trial per shipped object (seed 1000 + index), taken
before the flat-slide protocol was added: the default protocol must not change."""


def test_default_library_trials_are_unchanged_bit_for_bit():
    library = shipped_library()
    assert library.protocol == "in_hand"
    digest = hashlib.sha256()
    for k, name in enumerate(library.names()):
        trial = generate_trial(library[name], np.random.default_rng(1000 + k))
        digest.update(trial.frames.tobytes())
        digest.update(trial.joint_positions.tobytes())
    assert digest.hexdigest() == IN_HAND_CHECKSUM


def test_materials_library_is_the_datasets_twenty_flat_materials():
    library = materials_library()
    assert library.protocol == "flat_slide"
    assert library.names() == DATASET_MATERIALS
    assert all(library[n].geometry.shape == "flat" for n in library)
    assert library.with_role("prior") == DATASET_MATERIALS[0::2]
    assert library.with_role("new") == DATASET_MATERIALS[1::2]


def test_protocol_field_is_validated(base_object):
    lib = library_from_mapping({"protocol": "flat_slide", "objects": [base_object]})
    assert lib.protocol == "flat_slide"
    assert library_from_mapping({"objects": [base_object]}).protocol == "in_hand"
    with pytest.raises(ObjectLibraryError, match=r"field 'protocol'.*in_hand, flat_slide"):
        library_from_mapping({"protocol": "rolling", "objects": [base_object]}, "mine.yaml")
    with pytest.raises(ObjectLibraryError, match="set the same 'protocol'"):
        shipped_library().merged(lib)


def test_flat_slide_is_one_finger_at_the_documented_force_speed_and_duration():
    obj = materials_library()["Cork"]
    durations = set()
    for seed in range(6):
        trial = generate_flat_slide_trial(obj, np.random.default_rng(seed))
        durations.add(trial.duration_s)
        assert trial.sliding_fingers == ("ff",) and trial.holding_fingers == ()
        p = trial.parameters
        f = FINGERS.index("ff")
        assert p.normal_force_n[f] == pytest.approx(flat_slide.CONTACT_FORCE_N, rel=0.8)
        assert p.speed_m_s[f] == pytest.approx(flat_slide.SLIDE_SPEED_M_S, rel=0.3)
        assert np.count_nonzero(p.normal_force_n) == 1
        # one direction across the sample: speed times duration, less the start ramp
        assert p.stroke_length_m[f] == pytest.approx(
            p.speed_m_s[f] * (trial.duration_s - flat_slide.ACCELERATION_S / 2), rel=0.05
        )
        # the touching finger's PDC rises, the lifted fingers' PDC stays at rest
        hand = HandSensors.from_seed(DEFAULT_CONFIG.hand_seed)
        rest = hand.resting + p.drift.offset
        pdc_rise = trial.frames[:, :, PDC].astype(float) - rest[:, PDC]
        assert np.median(pdc_rise[:, f]) > 5.0
        assert np.all(np.abs(np.median(pdc_rise[:, 1:], axis=0)) < 10.0)
        assert trial.frames.shape[1:] == (5, 44)
    assert durations <= {6.0, 8.0}


def test_flat_slide_force_relaxes_and_is_deterministic():
    obj = materials_library()["Felt"]
    a = generate_flat_slide_trial(obj, np.random.default_rng(5))
    b = generate_flat_slide_trial(obj, np.random.default_rng(5))
    assert np.array_equal(a.frames, b.frames)
    pdc = a.frames[:, 0, PDC].astype(float)
    assert pdc[:50].mean() > pdc[-50:].mean() + 3.0


def test_stream_uses_the_librarys_protocol():
    library = materials_library()
    assert trial_generator(library.protocol) is generate_flat_slide_trial
    assert trial_generator(shipped_library().protocol) is generate_trial
    scheduler = ExplorationScheduler(library, seed=1, rest_s=0.1, approach_s=0.1,
                                     release_s=0.1)
    scheduler.request("Metal", 1)
    assert scheduler.trial_s == pytest.approx(0.3 + 8.0)
    starts = []
    n_slide = 0
    for _ in range(900):
        tick = scheduler.tick()
        starts += [e for e in tick.events if e.phase == "start"]
        n_slide += tick.phase == "slide"
    assert [(e.sliding_fingers, e.holding_fingers) for e in starts] == [(("ff",), ())]
    assert n_slide in (600, 800)


def test_calibration_stays_in_physical_ranges():
    for name, (low, high) in PHYSICAL_RANGES.items():
        value = getattr(FLAT_SLIDE_SENSOR, name)
        values = value if isinstance(value, tuple) else (value,)
        assert all(low <= v <= high for v in values), name
    lo, hi = FLAT_SLIDE_SENSOR.pac_band_hz
    assert 1.0 <= lo < 20.0 and 500.0 <= hi <= 1100.0
    assert len(FLAT_SLIDE_SENSOR.electrode_fluid_counts_per_n) == len(range(19))
    with pytest.raises(ConfigError, match="pdc_gain must be in"):
        FlatSlideSensor(pdc_gain=50.0)
    with pytest.raises(ConfigError, match="electrode_fluid_counts_per_n needs 19"):
        FlatSlideSensor(electrode_fluid_counts_per_n=(1.0, 2.0))
    trial = generate_flat_slide_trial(materials_library()["Metal"], np.random.default_rng(0))
    assert trial.frames[:, 0, ELECTRODES].min() >= 0


def _pac_rms(name: str, sensor: FlatSlideSensor, n: int = 4) -> float:
    """Median over ``n`` trials of the touching finger's PAC RMS about its resting level."""
    hand = HandSensors.from_seed(DEFAULT_CONFIG.hand_seed)
    f = FINGERS.index("ff")
    out = []
    for seed in range(n):
        trial = generate_flat_slide_trial(materials_library()[name],
                                          np.random.default_rng(seed), sensor=sensor)
        rest = hand.resting[f, PAC] + trial.parameters.drift.offset[f, PAC]
        out.append(float(np.sqrt(np.mean((trial.frames[:, f, PAC] - rest) ** 2))))
    return float(np.median(out))


def _pdc_end_over_start(name: str, n: int = 4) -> float:
    """Median over ``n`` trials of the touching finger's PDC rise over the last second
    divided by its rise over 0.3-1 s after touch-down."""
    hand = HandSensors.from_seed(DEFAULT_CONFIG.hand_seed)
    f = FINGERS.index("ff")
    out = []
    for seed in range(n):
        trial = generate_flat_slide_trial(materials_library()[name], np.random.default_rng(seed))
        rise = trial.frames[:, f, PDC] - (hand.resting[f, PDC]
                                          + trial.parameters.drift.offset[f, PDC])
        out.append(float(rise[-100:].mean() / rise[30:100].mean()))
    return float(np.median(out))


def test_held_press_relaxes_less_on_a_compliant_sample():
    """The stage holds the indentation: on wood the fingertip takes all of it and its creep
    relaxes the force almost fully (the real PDC falls to nothing on wood, board and
    paper); a foam 4 times as compliant as the fingertip takes most of it and keeps a
    good part of the force (the real PDC stays on foams and piles)."""
    wood, foam = _pdc_end_over_start("Wood hard"), _pdc_end_over_start("Foam")
    assert wood < 0.15 and foam > 0.25 and foam > 3.0 * wood
    g = np.array([1.0, 0.5, 0.1])
    assert np.allclose(contact.held_indentation_force(g, 1.0, 0.0), g)
    assert np.allclose(contact.held_indentation_force(g, 1.0, 4.0), 5.0 / (1.0 / g + 4.0))


def test_pac_level_is_mostly_common_to_all_materials():
    """The real PAC RMS barely follows the material (100-140 counts for 17 of the 20),
    so the rig's own force fluctuation carries most of it: the grippiest material (Eva)
    and the most slippery (Metal) stay within 1.5x of each other, not 3x."""
    assert FLAT_SLIDE_SENSOR.stage_fluctuation > FLAT_SLIDE_SENSOR.drag_fluctuation
    ratio = _pac_rms("Eva", FLAT_SLIDE_SENSOR) / _pac_rms("Metal", FLAT_SLIDE_SENSOR)
    assert 1.0 / 1.5 < ratio < 1.5


def test_touch_down_force_spread_is_the_fitted_one_and_checked():
    library = materials_library()
    forces = [flat_slide.draw_flat_slide(library["Cork"], np.random.default_rng(s)).force0_n
              for s in range(40)]
    assert np.std(forces) / np.mean(forces) == pytest.approx(flat_slide.CONTACT_FORCE_SPREAD,
                                                             rel=0.5)
    with pytest.raises(ConfigError, match="force_spread"):
        flat_slide.draw_flat_slide(library["Cork"], np.random.default_rng(0), force_spread=-0.1)


def test_speed_spread_zero_fixes_the_speed_and_keeps_the_draws_before_the_texture():
    """The texture's grid follows the speed, so the draws after it change with it."""
    library = materials_library()
    default = flat_slide.draw_flat_slide(library["Cork"], np.random.default_rng(3))
    fixed = flat_slide.draw_flat_slide(library["Cork"], np.random.default_rng(3),
                                       speed_spread=0.0)
    assert default.speed_m_s != flat_slide.SLIDE_SPEED_M_S
    assert fixed.speed_m_s == flat_slide.SLIDE_SPEED_M_S
    assert fixed.force0_n == default.force0_n
    assert fixed.orientation_rad == default.orientation_rad
    np.testing.assert_array_equal(fixed.location_mm, default.location_mm)
    speeds = [flat_slide.draw_flat_slide(library["Cork"], np.random.default_rng(s)).speed_m_s
              for s in range(40)]
    assert np.std(speeds) / np.mean(speeds) == pytest.approx(flat_slide.SPEED_SPREAD, rel=0.5)
    with pytest.raises(ConfigError, match="speed_spread"):
        flat_slide.draw_flat_slide(library["Cork"], np.random.default_rng(0), speed_spread=0.5)


def test_texture_vibration_follows_the_relaxing_force():
    """The pickup's RMS goes as sqrt(F(t)) while the contact relaxes, so the high-band
    PAC power falls over a trial with the force, not only the sensor noise's share."""
    from scipy import signal

    quiet = FLAT_SLIDE_SENSOR.replace(drag_fluctuation=0.0, stage_fluctuation=0.0,
                                      pac_noise_counts=0.5, vibration_gain=6.0,
                                      relaxed_fraction=0.2, relaxation_time_s=2.0)
    sos = signal.butter(4, 100.0, btype="highpass", fs=2200.0, output="sos")
    ratios = []
    for seed in range(3):
        trial = generate_flat_slide_trial(materials_library()["Cotton"],
                                          np.random.default_rng(seed), sensor=quiet)
        pac = signal.sosfiltfilt(sos, trial.frames[:, 0, PAC].astype(float).ravel())
        early, late = pac[100 * 22 : 200 * 22], pac[-150 * 22 :]
        ratios.append(np.sqrt(np.mean(late**2) / np.mean(early**2)))
    rigid = lambda t: 0.2 + 0.8 * np.exp(-t / 2.0)  # noqa: E731
    # cotton (1 mm/N) in series with the fingertip: F/F0 = (c_s + c_m) / (c_s / g + c_m)
    c_s, c_m = quiet.skin_compliance_mm_per_n, materials_library()["Cotton"].compliance_mm_per_n
    force = lambda t: (c_s + c_m) / (c_s / rigid(t) + c_m)  # noqa: E731
    expected = np.sqrt(force(6.25) / force(1.5))
    assert np.median(ratios) == pytest.approx(expected, abs=0.15)


def test_stage_part_need_not_follow_the_touch_down_force():
    """With ``stage_force_exponent`` 0 a harder press raises PDC but hardly the PAC level
    the stage imposes (the real PDC varies from trial to trial more than PAC does)."""
    import dataclasses

    hand = HandSensors.from_seed(DEFAULT_CONFIG.hand_seed)
    f = FINGERS.index("ff")
    draw = flat_slide.draw_flat_slide(materials_library()["Metal"], np.random.default_rng(0))
    harder = dataclasses.replace(draw, force0_n=1.5 * draw.force0_n)
    for exponent, expected in ((0.0, 1.0), (1.0, 1.5)):
        sensor = FLAT_SLIDE_SENSOR.replace(stage_force_exponent=exponent, vibration_gain=0.05)
        trials = [flat_slide.sense_flat_slide(d, sensor=sensor) for d in (draw, harder)]
        rest = hand.resting[f] + draw.drift.offset[f]
        pac = [float(np.std(t.frames[:, f, PAC] - rest[PAC])) for t in trials]
        pdc = [float(np.median(t.frames[:, f, PDC] - rest[PDC])) for t in trials]
        assert pac[1] / pac[0] == pytest.approx(expected, rel=0.1), exponent
        assert pdc[1] / pdc[0] == pytest.approx(1.5, rel=0.15)


def test_a_creeping_sample_gives_way_under_the_held_press():
    """The sample's creep (``creep_fraction``) lowers the held force on a compliant sample
    (most while the sample takes a large share of the indentation, before the fingertip
    has crept) and leaves a rigid one as the fingertip alone relaxes it."""
    t = np.array([0.0, 1.0, 4.0, 8.0])
    rigid = 0.05 + 0.95 * np.exp(-t / 2.0)
    for c_m, creep in ((4.0, 0.3), (0.01, 0.0)):
        elastic = contact.held_indentation_force(rigid, 1.0, c_m)
        creeping = contact.held_indentation_force(
            rigid, 1.0, c_m, contact.sample_creep(t, creep))
        assert creeping[0] == pytest.approx(1.0)
        ratio = creeping / elastic
        if creep:
            assert np.all(ratio[1:] < 0.95)
            k = 1.0 + creep * (1.0 - np.exp(-8.0 / contact.SAMPLE_CREEP_TIME_S))
            expected = (1.0 / rigid[-1] + c_m) / (1.0 / rigid[-1] + c_m * k)
            assert ratio[-1] == pytest.approx(expected)
        else:
            assert np.allclose(ratio, 1.0)
    library = materials_library()
    assert library["Foam"].creep_fraction > library["Wood hard"].creep_fraction
    assert library["Metal"].creep_fraction == 0.0
    assert all(o.creep_fraction == 0.0 for o in shipped_library().values())
