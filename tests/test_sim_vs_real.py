"""The flat-slide comparison with the real data (experiments/sim_vs_real.py and its sim_*
modules): the split, the statistics table and the calibration's moves, on simulated
stand-ins for the data."""

import dataclasses

import numpy as np
import pytest
from biotac_driver_sim.flat_slide import (
    FLAT_SLIDE_SENSOR,
    draw_flat_slide,
    sense_flat_slide,
)
from biotac_driver_sim.flat_slide_experimental import EXPERIMENTAL_OFF, FlatSlideExperimental
from biotac_driver_sim.objects import materials_library
from tactile_common.layout import PDC

from experiments.compare_real import TRIAL_STATISTICS, trial_offsets
from experiments.sim_calibration import (
    calibrate,
    calibrate_contact,
    calibrate_spreads,
    calibrate_trial_stage,
    calibrate_vibration,
)
from experiments.sim_spectrum import calibrate_spectrum
from experiments.sim_stats import (
    VIBRATION_STATISTICS,
    WITHIN_MATERIAL_STATISTICS,
    high_band_force_slope,
    pac_flatness,
    pdc_relaxation,
    split,
    statistics_table,
    vibration_stats,
    vibration_table,
    within_material_cv,
    within_material_table,
)


def _stats(names, sensor, seed, n=2):
    rng = np.random.default_rng(seed)
    library = materials_library()
    return [trial_offsets(sense_flat_slide(draw_flat_slide(library[m], rng), sensor=sensor))[0]
            for m in names for _ in range(n)]


def test_split_is_odd_numbered_for_fitting_and_even_numbered_held_out():
    fit, held_out = split(materials_library())
    assert fit[0] == "Carpet net" and held_out[0] == "Cotton" and held_out[-1] == "Metal"
    assert len(fit) == len(held_out) == 10 and not set(fit) & set(held_out)


def test_statistics_table_has_the_nine_statistics_with_quartiles():
    stats = _stats(["Cork", "Metal"], FLAT_SLIDE_SENSOR, seed=0)
    rows = statistics_table(stats, stats)
    assert [r["name"] for r in rows] == [name for name, _ in TRIAL_STATISTICS]
    assert len(rows) == 9
    for r in rows:
        assert r["real_q25"] <= r["real_median"] <= r["real_q75"]
        assert r["sim_median"] == r["real_median"] and r["inside_iqr"]


def test_calibration_moves_a_detuned_sensor_towards_the_target():
    names = ["Cork", "Felt"]
    target = _stats(names, FLAT_SLIDE_SENSOR, seed=1)
    detuned = FLAT_SLIDE_SENSOR.replace(pdc_gain=FLAT_SLIDE_SENSOR.pdc_gain * 2.0)
    fitted, cost = calibrate(target, materials_library(), names, per_material=2, seed=2,
                             rounds=1, start=detuned)
    assert abs(np.log(fitted.pdc_gain / FLAT_SLIDE_SENSOR.pdc_gain)) < np.log(1.5)
    assert np.isfinite(cost)


def _fake(label, pac_rms, pdc_delta):
    stats = _stats(["Cork"], FLAT_SLIDE_SENSOR, seed=0, n=1)[0]
    return dataclasses.replace(stats, label=label, pac_rms=pac_rms, pdc_delta=pdc_delta)


def test_within_material_spread_is_one_coefficient_of_variation_per_material():
    stats = [_fake("a", 90.0, 10.0), _fake("a", 110.0, 30.0),
             _fake("b", 50.0, 20.0), _fake("b", 50.0, 20.0), _fake("c", 70.0, 5.0)]
    expected = [np.std([90, 110], ddof=1) / 100, 0.0]
    assert within_material_cv(stats, "pac_rms") == pytest.approx(expected)
    rows = within_material_table(stats, stats)
    assert [r["name"] for r in rows] == [n for n, _ in WITHIN_MATERIAL_STATISTICS]
    assert rows[0]["inside_iqr"] and rows[0]["real_median"] == rows[0]["sim_median"]


def test_touch_down_force_spread_sets_the_trial_to_trial_spread_of_pdc_more_than_pac():
    """The shipped stage part is the same for every press (force exponent 0), so a varying
    touch-down force spreads PDC more than PAC RMS, as on the real rig (within-material
    CV of PDC about twice that of PAC RMS)."""
    library = materials_library()

    def cv(spread, key):
        rng = np.random.default_rng(3)
        stats = [trial_offsets(sense_flat_slide(draw_flat_slide(
            library["Metal"], rng, force_spread=spread, relaxation_spread=0.0)))[0]
            for _ in range(6)]
        return within_material_cv(stats, key)[0]

    assert cv(0.2, "pdc_delta") > 2.0 * cv(0.0, "pdc_delta")
    assert cv(0.2, "pac_rms") < 2.0 * cv(0.0, "pac_rms")  # the texture's share goes as sqrt(F)
    assert cv(0.2, "pdc_delta") > 2.0 * cv(0.2, "pac_rms")


def test_spread_fit_recovers_wide_spreads_from_their_own_trials():
    names = ["Cork", "Felt"]
    library = materials_library()
    rng = np.random.default_rng(5)
    target = [trial_offsets(sense_flat_slide(draw_flat_slide(
        library[m], rng, force_spread=0.2, relaxation_spread=0.45)))[0]
        for m in names for _ in range(8)]
    (force, relaxation, exponent), scores = calibrate_spreads(
        target, library, names, per_material=8, seed=6, force_grid=(0.0, 0.2),
        relaxation_grid=(0.0, 0.45), exponent_grid=(FLAT_SLIDE_SENSOR.stage_force_exponent,))
    assert [(r["force_spread"], r["relaxation_spread"]) for r in scores] == [
        (0.0, 0.0), (0.0, 0.45), (0.2, 0.0), (0.2, 0.45)]
    assert (force, relaxation) != (0.0, 0.0)
    assert exponent == FLAT_SLIDE_SENSOR.stage_force_exponent
    assert scores[0]["cost"] > 3.0 * min(r["cost"] for r in scores)


def test_stroke_stage_fit_recovers_a_wide_spread_from_its_own_trials():
    names = ["Metal", "Paper 1"]
    library = materials_library()
    rng = np.random.default_rng(5)
    wide = FlatSlideExperimental(trial_stage_spread=0.3)
    target = [trial_offsets(sense_flat_slide(draw_flat_slide(
        library[m], rng, experimental=wide)))[0] for m in names for _ in range(10)]
    spread, scores = calibrate_trial_stage(target, names, FLAT_SLIDE_SENSOR, EXPERIMENTAL_OFF,
                                           seed=6, per_material=10, grid=(0.0, 0.3))
    assert [r["trial_stage_spread"] for r in scores] == [0.0, 0.3]
    assert spread == 0.3 and scores[0]["cost"] > 3.0 * scores[1]["cost"]
    assert scores[1]["pac_rms_cv"] > 2.0 * scores[0]["pac_rms_cv"]


def test_relaxation_spread_sets_the_trial_to_trial_spread_of_pdc():
    library = materials_library()

    def cv(spread):
        rng = np.random.default_rng(3)
        stats = [trial_offsets(sense_flat_slide(draw_flat_slide(
            library["Cork"], rng, force_spread=0.0, relaxation_spread=spread)))[0]
            for _ in range(8)]
        return within_material_cv(stats, "pdc_delta")[0]

    assert cv(0.45) > 2.0 * cv(0.0)


def _vibration(names, sensor, seed, n=2):
    rng = np.random.default_rng(seed)
    library = materials_library()
    out = []
    for m in names:
        for _ in range(n):
            stats, (offsets, _) = trial_offsets(
                sense_flat_slide(draw_flat_slide(library[m], rng), sensor=sensor))
            out.append((stats, offsets))
    return out


def test_spectral_flatness_is_high_for_sensor_noise_and_low_for_texture():
    noise_only = FLAT_SLIDE_SENSOR.replace(vibration_gain=0.05, pac_noise_counts=12.0)
    texture = FLAT_SLIDE_SENSOR.replace(vibration_gain=8.0, pac_noise_counts=1.0)
    flat_noise = [pac_flatness(s) for s, _ in _vibration(["Cork", "Felt"], noise_only, 0)]
    flat_texture = [pac_flatness(s) for s, _ in _vibration(["Cork", "Felt"], texture, 0)]
    assert min(flat_noise) > 0.8
    assert max(flat_texture) < 0.5


def _frames(pdc, high_band_rms, seed=0):
    """Offset frames: PDC as given, PAC white noise whose RMS per frame is given."""
    rng = np.random.default_rng(seed)
    frames = np.zeros((len(pdc), 44))
    frames[:, 2] = pdc
    frames[:, 3:25] = 200.0 + rng.standard_normal((len(pdc), 22)) * high_band_rms[:, None]
    return frames


def test_high_band_power_follows_the_force_only_when_it_is_not_noise():
    pdc = 5.0 + 60.0 * np.exp(-np.arange(800) / 200.0)
    noise = high_band_force_slope(_frames(pdc, np.full(800, 6.0)))
    follows = high_band_force_slope(_frames(pdc, 6.0 * np.sqrt(pdc / pdc[0])))
    assert abs(noise) < 0.1
    assert follows == pytest.approx(1.0, abs=0.1)
    assert np.isnan(high_band_force_slope(_frames(np.full(800, 1.0), np.full(800, 6.0))))
    assert np.isnan(high_band_force_slope(_frames(pdc[:150], np.full(150, 6.0))))


def test_vibration_table_has_its_statistics_and_skips_undefined_trials():
    trials = _vibration(["Cork"], FLAT_SLIDE_SENSOR, 0, n=3)
    vib = [vibration_stats(s, f) for s, f in trials]
    vib.append(dataclasses.replace(vib[0], force_slope=float("nan")))
    rows = vibration_table(vib, vib)
    assert [r["name"] for r in rows] == [name for name, _ in VIBRATION_STATISTICS]
    assert all(np.isfinite(r["sim_median"]) and r["inside_iqr"] for r in rows)


def test_vibration_fit_tells_a_texture_dominated_band_from_a_noisy_one():
    names = ["Cork", "Felt"]
    truth = FLAT_SLIDE_SENSOR.replace(vibration_gain=6.0, pac_noise_counts=8.5)
    target = _vibration(names, truth, seed=1, n=3)
    start = FLAT_SLIDE_SENSOR.replace(vibration_gain=1.0, pac_noise_counts=12.0)
    fitted, table = calibrate_vibration(
        [s for s, _ in target], [f for _, f in target], materials_library(), names,
        per_material=3, seed=2, sensor=start, gains=(1.0, 6.0))
    assert [row["vibration_gain"] for row in table] == [1.0, 6.0]
    assert fitted.vibration_gain == 6.0
    assert table[1]["cost"] < table[0]["cost"]


def test_pdc_relaxation_is_the_last_second_over_the_settled_press():
    frames = np.zeros((800, 44))
    frames[30:100, PDC] = 60.0
    frames[-100:, PDC] = 15.0
    assert pdc_relaxation(frames) == pytest.approx(0.25)
    frames[30:100, PDC] = 0.0
    assert pdc_relaxation(frames) == pytest.approx(15.0)  # no press: divided by 1 count


def test_contact_fit_tells_a_soft_fingertip_from_a_stiff_one():
    """Trials of a stiff fingertip (0.1 mm/N: the foam takes nearly all the held
    indentation and keeps its force while wood's relaxes) and of a compliant one (2 mm/N:
    the foam relaxes nearly as far as wood) are told apart by the pooled PDC and
    relaxation quartiles alone, no labels needed (the grid's neighbours can trade with
    the relaxed fraction, so not to the grid point)."""
    names = ["Wood hard", "Foam"]
    library = materials_library()
    fits = {}
    for skin in (0.1, 2.0):
        truth = FLAT_SLIDE_SENSOR.replace(skin_compliance_mm_per_n=skin,
                                          relaxed_fraction=0.05, relaxation_time_s=2.0)
        rng = np.random.default_rng(7)
        pairs = [trial_offsets(sense_flat_slide(draw_flat_slide(library[m], rng),
                                                sensor=truth)) for m in names for _ in range(4)]
        fitted, scores = calibrate_contact(
            [s for s, _ in pairs], [offsets for _, (offsets, _) in pairs], library, names,
            per_material=4, seed=8)
        assert len(scores) == 45
        fits[skin] = fitted.skin_compliance_mm_per_n
    assert fits[0.1] <= 0.25 and fits[2.0] >= 1.0


def test_spectrum_fit_keeps_pac_rms_and_finds_a_wide_band_again():
    """Trials whose force fluctuation is wide (16 Hz, a 10 Hz high-pass) are fitted back to
    a wide band from the shipped 6 Hz one, each grid point at the PAC RMS of the target."""
    names = ["Cork", "Felt"]
    truth = FLAT_SLIDE_SENSOR.replace(pac_band_hz=(10.0, 1040.0), drag_bandwidth_hz=16.0)
    target = _stats(names, truth, seed=3, n=3)
    fitted, rows = calibrate_spectrum(target, materials_library(), names, per_material=3,
                                      seed=4)
    assert len(rows) == 24
    assert fitted.drag_bandwidth_hz >= 8.0
    rms = float(np.median([t.pac_rms for t in target]))
    assert all(abs(np.log(r["pac_rms"] / rms)) < np.log(1.5) for r in rows
               if r["drag_bandwidth_hz"] >= 4.0)


@pytest.mark.parametrize("module", ["sim_vs_real", "compare_real", "sim_tilt"])
def test_a_damaged_or_missing_dataset_is_refused_with_its_name(module, tmp_path, capsys):
    import importlib

    command = importlib.import_module(f"experiments.{module}")
    assert command.main(["--data", str(tmp_path)]) == 2
    assert "biotac_slide_20_50.npz" in capsys.readouterr().err
    (tmp_path / "biotac_slide_20_50.npz").write_bytes(b"not a zip")
    assert command.main(["--data", str(tmp_path)]) == 2
    assert "not a readable npz dataset" in capsys.readouterr().err
