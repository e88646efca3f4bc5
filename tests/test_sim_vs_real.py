"""The flat-slide comparison with the real data (experiments/sim_vs_real.py): the split,
the statistics table and the calibration's moves, on simulated stand-ins for the data."""

import dataclasses

import numpy as np
import pytest
from biotac_driver_sim.flat_slide import (
    FLAT_SLIDE_SENSOR,
    draw_flat_slide,
    sense_flat_slide,
)
from biotac_driver_sim.objects import materials_library

from experiments.compare_real import TRIAL_STATISTICS, trial_offsets
from experiments.sim_vs_real import (
    FORCE_SPREAD_GRID,
    WITHIN_MATERIAL_STATISTICS,
    calibrate,
    calibrate_force_spread,
    split,
    statistics_table,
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


def test_touch_down_force_spread_sets_the_trial_to_trial_spread_of_pac_rms():
    library = materials_library()

    def cv(spread):
        rng = np.random.default_rng(3)
        stats = [trial_offsets(sense_flat_slide(
            draw_flat_slide(library["Cork"], rng, force_spread=spread)))[0] for _ in range(6)]
        return within_material_cv(stats, "pac_rms")[0]

    assert cv(0.2) > 1.3 * cv(0.0)


def test_force_spread_fit_recovers_a_wide_spread_from_its_own_trials():
    names = ["Cork", "Felt"]
    library = materials_library()
    rng = np.random.default_rng(5)
    target = [trial_offsets(sense_flat_slide(
        draw_flat_slide(library[m], rng, force_spread=0.2)))[0] for m in names for _ in range(6)]
    spread, scores = calibrate_force_spread(target, library, names, per_material=6, seed=6)
    assert [s for s, _ in scores] == list(FORCE_SPREAD_GRID)
    assert spread >= 0.1
