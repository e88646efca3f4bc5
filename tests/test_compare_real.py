"""The simulator-vs-real comparison script (experiments/compare_real.py) runs and compares."""

from biotac_driver_sim.objects import shipped_library

from experiments.compare_real import simulated_trials, summary


def test_comparison_statistics_run_on_simulated_trials():
    stats, raw = simulated_trials(shipped_library(), ["soap", "paper box"], 2, seed=0)
    assert len(stats) == len(raw) == 4
    assert all(s.pac_rms > 0 and s.pdc_delta > 50 for s in stats)
    rows = summary(stats, stats)
    assert len(rows) == 12
    assert all(real == sim for _, real, sim in rows)
