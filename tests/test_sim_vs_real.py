"""The flat-slide comparison with the real data (experiments/sim_vs_real.py): the split,
the statistics table and the calibration's moves, on simulated stand-ins for the data."""

import numpy as np
from biotac_driver_sim.flat_slide import (
    FLAT_SLIDE_SENSOR,
    draw_flat_slide,
    sense_flat_slide,
)
from biotac_driver_sim.objects import materials_library

from experiments.compare_real import TRIAL_STATISTICS, trial_offsets
from experiments.sim_vs_real import calibrate, split, statistics_table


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
