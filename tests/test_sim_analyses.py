"""The flat-slide analyses behind docs/simulator.md's "What is left" (experiments.sim_sessions,
sim_pac_time, sim_tilt, sim_texture): recording sessions, the PAC time course, the tilt fit
and the texture bands' spreads, on known synthetic inputs and simulated stand-ins."""


import importlib

import numpy as np
import pytest
from biotac_driver_sim.flat_slide import (
    draw_flat_slide,
)
from biotac_driver_sim.objects import materials_library
from tactile_common.layout import PDC

from experiments.sim_sessions import (
    block_spread,
    block_variance,
    press_response,
    press_spread,
    r_squared,
    simulated_press,
    trend_share,
    within_block_fit,
)
from experiments.sim_texture import (
    Spread,
    band_edges_hz,
    level_and_shape,
    material_means,
    mid_band_names,
    rms_height_um,
    spreads,
)


def test_session_block_arithmetic_on_a_known_block_effect():
    """Two blocks of three trials whose means differ by 2: the ratio, the block variance
    net of the within spread, the trend share and the press spread are the hand values."""
    values = np.array([0.0, 1.0, 2.0, 2.0, 3.0, 4.0])
    blocks = np.array([0, 0, 0, 1, 1, 1])
    between, within = block_spread(values, blocks)
    assert between == pytest.approx(2.0)  # block means 1 and 3
    assert within == pytest.approx(1.0)
    assert block_variance(values, blocks) == pytest.approx(2.0 - 1.0 / 3.0)
    # each block is a straight line in its recording order: the trend explains all of it
    assert trend_share(values, blocks, np.array([0, 1, 2, 0, 1, 2])) == pytest.approx(1.0)
    assert trend_share(values, blocks, np.array([0, 2, 1, 1, 0, 2])) == pytest.approx(0.25)
    assert r_squared(np.array([1.0, 3.0, 5.0]), np.array([0.0, 1.0, 2.0])) == pytest.approx(1.0)
    # a response of 0.5 per log factor needs twice the missing spread; none when sim has it
    assert press_spread(0.0730, 0.0034, 0.5) == pytest.approx(2.0 * np.sqrt(0.0696))
    assert press_spread(0.01, 0.02, 0.9) == 0.0


def test_within_block_fit_ignores_the_step_between_blocks():
    """A cue that follows the trial's press with slope 2 inside each block but steps the
    other way between blocks: the within-block fit finds 2 and R² 1, the noise lowers R²."""
    press = np.array([0.0, 0.1, 0.2, 1.0, 1.1, 1.2])
    blocks = np.array([0, 0, 0, 1, 1, 1])
    values = 2.0 * press - 5.0 * blocks
    assert within_block_fit(values, press, blocks) == pytest.approx((2.0, 1.0))
    noisy = values + np.array([0.1, -0.1, 0.0, 0.0, 0.1, -0.1])
    slope, r2 = within_block_fit(noisy, press, blocks)
    assert 0.0 < r2 < 0.9 and slope == pytest.approx(2.0 - 0.5)
    assert values[0] == 0.0  # the inputs are not demeaned in place


def test_simulated_press_responds_to_the_touch_down_force():
    """The press the calibration reads (log PDC 0.3-1 s) follows the touch-down force
    nearly one for one, and the same seed gives the same trials."""
    a, blocks = simulated_press(("Eva", "Cork"), 2, 5)
    b, _ = simulated_press(("Eva", "Cork"), 2, 5)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(blocks, [0, 0, 1, 1])
    assert 0.6 < press_response(("Eva", "Cork"), 2, 5) < 1.2


COMPOSITE_CHECKSUM = "0ccbbf156af7ce1665b50156223ed212ee343f9b1b5f73ebefea2b98a973487a"
"""sha256 of frames and joints of one composite trial of each of Cork, Metal, Foam, Cotton
(seed 2000 + index, session press factor 1.3), taken with the round-6 model's own code
(the contact-coupled stage on the round-5 composite) before it became options."""


def test_composite_reproduces_the_measured_model_bit_for_bit():
    import hashlib

    from biotac_driver_sim.flat_slide import generate_flat_slide_trial
    from biotac_driver_sim.flat_slide_experimental import RecordingSession

    from experiments.sim_experimental import EXPERIMENTS

    sensor, options = EXPERIMENTS["composite"]
    library = materials_library()
    digest = hashlib.sha256()
    for i, name in enumerate(("Cork", "Metal", "Foam", "Cotton")):
        trial = generate_flat_slide_trial(library[name], np.random.default_rng(2000 + i),
                                          sensor=sensor, experimental=options,
                                          session=RecordingSession(press_factor=1.3))
        digest.update(trial.frames.tobytes())
        digest.update(trial.joint_positions.tobytes())
    assert digest.hexdigest() == COMPOSITE_CHECKSUM


def test_material_sessions_move_each_materials_press_and_nothing_when_off():
    from biotac_driver_sim.flat_slide_experimental import NO_SESSION

    from experiments.sim_experimental import EXPERIMENTS, material_session

    library = materials_library()
    assert all(material_session(n, 0, EXPERIMENTS[name][1]) is NO_SESSION
               for n in library.names() for name in ("none", "pitch", "pdc"))
    options = EXPERIMENTS["composite"][1]
    assert material_session("Cork", 0, options) == material_session("Cork", 0, options)
    factors = np.array([material_session(n, 0, options).press_factor
                        for n in library.names()])
    assert len(set(factors)) == 20 and 0.15 < np.std(np.log(factors)) < 0.45
    session = material_session("Cork", 0, options)
    off = [draw_flat_slide(library["Cork"], np.random.default_rng(s)).force0_n
           for s in range(5)]
    on = [draw_flat_slide(library["Cork"], np.random.default_rng(s), session=session).force0_n
          for s in range(5)]
    assert np.mean(on) == pytest.approx(session.press_factor * np.mean(off), rel=1e-12)


@pytest.mark.parametrize(("module", "missing"), [
    ("sim_sessions", "biotac_slide_20_50.npz: no such file"),
    ("sim_texture", "real dataset not found"),
])
def test_an_analysis_without_the_dataset_is_a_clear_error(module, missing, tmp_path, capsys):
    analysis = importlib.import_module(f"experiments.{module}")
    assert analysis.main(["--data", str(tmp_path)]) == 2
    assert missing in capsys.readouterr().err
    (tmp_path / "biotac_slide_20_50.npz").write_bytes(b"not a zip")
    assert analysis.main(["--data", str(tmp_path)]) == 2
    assert "not a readable npz dataset" in capsys.readouterr().err


def _lagged_trial(tau_s: float, step_s: float = 1e6, n: int = 800) -> np.ndarray:
    """Offset frames whose PDC relaxes with ``tau_s`` (and drops to a tenth at ``step_s``)
    and whose 20 Hz (stage band) PAC tone follows the PDC 1 s late, over a steady 700 Hz
    (texture band) tone."""
    from tactile_common.layout import PAC

    def force(t: np.ndarray) -> np.ndarray:
        return np.exp(-np.maximum(t, 0.0) / tau_s) * np.where(t < step_s, 1.0, 0.1)

    t_pac = np.arange(n * 22) / 2200.0
    frames = np.zeros((n, 44))
    frames[:, PDC] = 100.0 * force(np.arange(n) / 100.0)
    pac = (50.0 * force(t_pac - 1.0) * np.sin(2 * np.pi * 20.0 * t_pac)
           + 5.0 * np.sin(2 * np.pi * 700.0 * t_pac))
    frames[:, PAC] = pac.reshape(n, 22)
    return frames


def test_pac_time_course_finds_the_lag_and_the_fall_of_a_known_stage_band():
    from experiments.sim_pac_time import (
        LAGS_S,
        binned_r2,
        fall_time,
        lagged_pairs,
        per_second,
        ramp_better,
        time_course,
    )

    c = time_course("x", _lagged_trial(3.0))
    # the stage band follows the tone's amplitude, the texture band stays, PDC relaxes
    assert c.stage[12] == pytest.approx(np.exp(-2.0 / 3.0) / np.exp(-0.0), rel=0.1)
    assert np.all(np.abs(c.texture[4:] - 1.0) < 0.1)
    assert c.pdc[-1] == pytest.approx(np.exp(-7.875 / 3.0) / np.mean(
        np.exp(-np.arange(30, 100) / 300.0)), rel=0.05)
    # the 1 s running mean of exp(-(t - 1)/3), centred, falls below 0.7 near
    # t = 1 + 3 ln(1/0.7), on the 0.25 s grid
    assert fall_time(c) == pytest.approx(1.0 + 3.0 * np.log(1 / 0.7), abs=0.3)
    assert np.isnan(fall_time(time_course("x", _lagged_trial(1e6))))
    courses = [time_course("x", _lagged_trial(tau, step))
               for tau in (2.0, 4.0) for step in (2.5, 3.5, 4.5, 5.5)]
    r2 = {lag: binned_r2(*lagged_pairs(courses, lag)) for lag in LAGS_S}
    assert max(r2, key=r2.get) == 1.0 and r2[1.0] > r2[0.0] + 0.05
    profile = per_second(courses, "pdc")
    assert len(profile) == 7 and all(np.diff(profile) < 0)
    # an exponential PDC is a relaxation, a straight fall to 0 a ramp
    assert ramp_better(c) is False
    ramp = _lagged_trial(1e6)
    ramp[:, PDC] = 100.0 * np.maximum(1.0 - np.arange(800) / 500.0, 0.0)
    assert ramp_better(time_course("x", ramp)) is True


def test_tilt_fit_scores_profiles_by_their_squared_differences():
    from experiments.sim_pac_time import profile_cost, time_course

    slow = [time_course("x", _lagged_trial(6.0))]
    fast = [time_course("x", _lagged_trial(2.0))]
    assert profile_cost(slow, slow, "pdc") == 0.0
    assert profile_cost(fast, slow, "pdc") > profile_cost(slow, fast, "texture") >= 0.0
    assert profile_cost(fast, slow, "pdc") == pytest.approx(profile_cost(slow, fast, "pdc"))


def test_texture_spreads_separate_the_material_means_from_the_trials_spread():
    rng = np.random.default_rng(0)
    labels = [m for m in "abcd" for _ in range(400)]
    centre = {"a": 0.0, "b": 1.0, "c": 2.0, "d": 3.0}
    # column 0: means 1 apart, trials SD 0.5; column 1: no material effect, SD 2
    X = np.column_stack([[centre[m] for m in labels] + 0.5 * rng.standard_normal(1600),
                         2.0 * rng.standard_normal(1600)])
    wide, flat = spreads(X, labels)
    assert wide.between_sd == pytest.approx(np.std([0, 1, 2, 3], ddof=1), rel=0.02)
    assert wide.within_sd == pytest.approx(0.5, rel=0.05)
    assert wide.ratio == pytest.approx(wide.between_sd ** 2 / 0.25, rel=0.1)
    assert flat.within_sd == pytest.approx(2.0, rel=0.05)
    assert flat.ratio < 0.02
    assert isinstance(wide, Spread)


def test_level_and_shape_split_the_bands_between_material_variance():
    rng = np.random.default_rng(1)
    shape = rng.standard_normal((5, 7))
    level_only = np.array([0.0, 1.0, -1.0, 2.0, 0.5])[:, None] + np.zeros((5, 7))
    level, level_var, shape_var = level_and_shape(level_only + 3.0)
    np.testing.assert_allclose(level, [-0.5, 0.5, -1.5, 1.5, 0.0])
    assert shape_var == pytest.approx(0.0, abs=1e-12)
    both = level_only + shape
    _, level_var, shape_var = level_and_shape(both)
    total = float(np.mean(np.var(both, axis=0, ddof=1)))
    assert level_var + shape_var == pytest.approx(total, rel=1e-12)
    means = material_means(np.array([[1.0], [3.0], [10.0]]), ["x", "x", "y"], ["y", "x"])
    np.testing.assert_allclose(means, [[10.0], [2.0]])
    x = np.arange(10.0)
    assert r_squared(3.0 * x - 1.0, x) == pytest.approx(1.0)  # the level's R² on the press
    assert r_squared(np.where(x % 2 == 0, 1.0, -1.0) + 0.0 * x, x) < 0.05


def test_texture_bands_and_heights_come_from_the_descriptor_and_the_library():
    from texture_features.descriptors import DEFAULT_CONFIG, descriptor_names

    mid = mid_band_names(descriptor_names(DEFAULT_CONFIG))
    assert [band_edges_hz(n) for n in (mid[0], mid[-1])] == [(18.0, 24.14), (104.9, 140.7)]
    assert len(mid) == 7
    library = materials_library()
    assert rms_height_um(library, "Felt") == pytest.approx(30.0)  # roughness only
    assert rms_height_um(library, "Metal") == pytest.approx((0.25 + 0.5) ** 0.5)


def test_session_seed_redraws_a_session_models_sessions_and_nothing_else():
    from biotac_driver_sim.objects import ObjectLibrary, materials_library

    from experiments.sim_learning import simulated_materials_set

    full = materials_library()
    library = ObjectLibrary([full["Cork"], full["Foam"]], protocol=full.protocol)

    def x(model: str, session_seed: int | None) -> np.ndarray:
        return simulated_materials_set(library, 2, 0, model, session_seed=session_seed).X

    assert np.array_equal(x("session", None), x("session", 0))
    assert not np.array_equal(x("session", None), x("session", 1))
    assert np.array_equal(x("none", None), x("none", 1))  # no sessions to re-draw


def test_gap_standard_error_adds_the_two_runs_in_quadrature_and_refuses_unequal_curves():
    from experiments.errors import ProtocolError
    from experiments.sim_learning import gap_standard_error

    assert gap_standard_error([0.03, 0.0], [0.04, 0.02]) == pytest.approx([0.05, 0.02])
    with pytest.raises(ProtocolError, match="curves of 2 and 1 points"):
        gap_standard_error([0.03, 0.0], [0.04])


def test_learning_sets_without_named_descriptors_keep_the_rest_and_refuse_unknown_names():
    from experiments.datasets import DescriptorSet
    from experiments.errors import ProtocolError
    from experiments.sim_learning import without

    data = DescriptorSet(np.arange(12.0).reshape(4, 3), ("a", "a", "b", "b"),
                         ("x", "y", "z"), "test")
    kept = without(data, ["y"])
    assert kept.names == ("x", "z")
    np.testing.assert_array_equal(kept.X, data.X[:, [0, 2]])
    assert kept.labels == data.labels
    assert without(data, ()).names == data.names
    with pytest.raises(ProtocolError, match="no descriptors named"):
        without(data, ["w"])


def test_without_part_removes_one_part_of_a_surface_and_keeps_the_rest():
    from experiments.sim_texture import PARTS, without_part

    cork = materials_library()["Cork"]
    assert without_part(cork, "shipped") == cork
    bare = without_part(cork, "components")
    assert bare.surface.components == () and bare.surface.roughness_um == 30.0
    smooth = without_part(cork, "roughness")
    assert smooth.surface.roughness_um == 0.0
    assert smooth.surface.components == cork.surface.components
    steady = without_part(cork, "stick_slip")
    assert steady.friction.stick_slip == 0.0 and steady.surface == cork.surface
    assert steady.friction.kinetic == cork.friction.kinetic
    assert PARTS[0] == "shipped"


def _bands_frames(pac_rate_signal, pdc):
    """Offset frames (n, 44) whose PAC is ``pac_rate_signal`` and PDC ``pdc`` per frame."""
    from tactile_common.layout import N_PAC, PAC

    n = pdc.size
    frames = np.zeros((n, 44))
    frames[:, PAC] = pac_rate_signal.reshape(n, N_PAC)
    frames[:, PDC] = pdc
    return frames


def test_trial_bands_tell_a_ringing_peak_from_a_noise_floor():
    from tactile_common.layout import PAC_RATE_HZ

    from experiments.sim_texture_physics import trial_bands

    rng = np.random.default_rng(0)
    n = 800
    t = np.arange(n * 22) / PAC_RATE_HZ
    pdc = np.full(n, 100.0)
    noise = trial_bands("noise", _bands_frames(rng.standard_normal(t.size), pdc))
    tone = trial_bands("tone", _bands_frames(
        20.0 * np.sin(2 * np.pi * 60.0 * t) + rng.standard_normal(t.size), pdc))
    assert abs(tone.peak_hz - 60.0) <= 2.0
    assert tone.prominence > 50.0 > 5.0 > noise.prominence
    assert abs(noise.slope) < 0.3
    assert tone.mid.size == noise.mid.size == 14  # 0.5 s windows from 1 s of 8 s
    assert tone.mid.mean() > noise.mid.mean() + 2.0
    assert np.all(np.abs(tone.window_peak_hz - 60.0) <= 2.0)
    assert tone.level > noise.level + 1.0
    assert 0.1 < noise.burst < 0.3 and 0.1 < tone.burst < 0.3
    bursts = np.zeros(t.size)
    bursts[::round(PAC_RATE_HZ)] = 1.0  # one slip a second, ringing at 60 Hz for 50 ms
    ring = np.convolve(bursts, np.exp(-t[:110] / 0.01) * np.sin(2 * np.pi * 60 * t[:110]))
    slips = trial_bands("slips", _bands_frames(
        100.0 * ring[:t.size] + rng.standard_normal(t.size), pdc))
    assert slips.burst > 0.8


def test_within_trial_correlation_follows_the_press_that_sets_the_band():
    from experiments.sim_texture_physics import trial_bands, within_trial_r

    rng = np.random.default_rng(1)
    n = 800
    press = np.linspace(200.0, 20.0, n)
    amp = np.repeat(press / 200.0, 22)
    follows = trial_bands("a", _bands_frames(amp * 30.0 * rng.standard_normal(amp.size), press))
    steady = trial_bands("b", _bands_frames(30.0 * rng.standard_normal(amp.size), press))
    assert within_trial_r([follows], "pdc") > 0.95
    assert abs(within_trial_r([steady], "pdc")) < 0.6


def test_physical_fields_and_within_material_ranks():
    from experiments.sim_texture_physics import (
        TrialBands,
        field_spearman,
        physical_fields,
        within_material_spearman,
    )

    library = materials_library()
    order = library.names()
    fields = physical_fields(library, order)
    assert order[int(np.argmin(fields["log compliance"]))] == "Metal"
    assert fields["kinetic friction"][order.index("Metal")] == 0.28
    assert field_spearman(fields["stick-slip"], fields)["stick-slip"] == pytest.approx(1.0)
    empty = np.zeros(3)

    def trial(label, press, mid):
        return TrialBands(label, press, mid, 0.2, np.full(3, mid), empty, empty, empty,
                          empty, 0.0, 0.0, 0.0)

    # material A is louder and harder pressed than B, but within each the louder trial
    # is the lighter press: the within-material rank is negative
    trials = [trial("A", 5.0, 6.1), trial("A", 5.2, 6.0), trial("A", 5.4, 5.9),
              trial("B", 3.0, 3.1), trial("B", 3.2, 3.0), trial("B", 3.4, 2.9)]
    assert within_material_spearman(trials, "press", "mid") < -0.8


def test_texture_physics_without_the_dataset_is_a_clear_error(tmp_path, capsys):
    from experiments import sim_texture

    assert sim_texture.main(["--physics", "--data", str(tmp_path)]) == 2
    assert "sim-texture" in capsys.readouterr().err


def test_quartile_cost_is_zero_on_the_same_sample_and_grows_with_a_shift():
    from experiments.sim_texture_physics import quartile_cost

    x = np.random.default_rng(0).normal(5.0, 0.3, 200)
    assert quartile_cost(x, x) == 0.0
    assert quartile_cost(x + 1.0, x) == pytest.approx(3.0)


def test_stage_through_the_sample_quiets_a_soft_sample_and_leaves_a_rigid_one():
    """The variants with the stage's vibration passed on through the sample: on the same
    draws a rigid sample (Metal) keeps the stiffness-coupled stage's 18-141 Hz level up to
    the re-fitted stage level, a soft one (Foam, 4 mm/N, a fifth of the force) falls well
    below it, so the level follows the compliance (the measured negative result)."""
    from experiments.sim_experimental import EXPERIMENTS, STIFF_STAGE_LEVEL, STIFF_THROUGH_LEVEL
    from experiments.sim_texture_physics import simulated_trial_bands

    for name in ("through", "stiffness-through", "stiffness-session-through",
                 "stiffness-through-patch"):
        assert EXPERIMENTS[name][1].stage_through_sample
    assert not any(options.stage_through_sample for name, (_, options) in EXPERIMENTS.items()
                   if "through" not in name)

    def levels(model: str) -> dict[str, float]:
        trials = simulated_trial_bands(("Metal", "Foam"), 2, 0, model)
        return {m: float(np.mean([t.level for t in trials if t.label == m]))
                for m in ("Metal", "Foam")}

    stiff, through = levels("stiffness"), levels("stiffness-through")
    rigid_gain = 2.0 * np.log(STIFF_THROUGH_LEVEL / STIFF_STAGE_LEVEL)
    assert through["Metal"] - stiff["Metal"] == pytest.approx(rigid_gain, abs=0.3)
    assert through["Foam"] - stiff["Foam"] < rigid_gain - 1.0


def test_session_stage_spread_recovers_a_known_session_factor_and_nothing_without_one():
    from experiments.sim_texture_physics import session_stage_spread

    rng = np.random.default_rng(0)
    sim = rng.normal(5.0, 0.3, 400)
    slope = np.full(400, 2.0)  # log power = 2 log amplitude: a stage-only band
    real = sim + 0.7 + slope * 0.25 * rng.standard_normal(400)
    fit = session_stage_spread(real, sim, slope, 0.0)
    assert fit["spread"] == pytest.approx(0.25, rel=0.1)
    assert fit["topping_up"] == pytest.approx(0.25, rel=0.15)
    same = session_stage_spread(sim + 0.7, sim, slope, 0.0)
    assert same["spread"] == pytest.approx(0.0, abs=1e-6) and same["topping_up"] == 0.0
    # sampling noise of the means is not taken for a session effect
    noisy = session_stage_spread(real, sim, slope, float(np.var(real - sim, ddof=1)))
    assert noisy["spread"] == 0.0


def test_session_stage_variants_keep_the_press_of_their_press_only_sessions():
    from experiments.sim_experimental import EXPERIMENTS, material_session

    rig = EXPERIMENTS["stiffness-session-patch-rig"][1]
    press = EXPERIMENTS["stiffness-session-patch"][1]
    assert rig.session_stage_spread > 0.0 and press.session_stage_spread == 0.0
    for name in ("Cork", "Metal", "Foam"):
        a, b = material_session(name, 0, rig), material_session(name, 0, press)
        assert a.press_factor == b.press_factor and b.stage_factor == 1.0
        assert a.stage_factor != 1.0
    only = material_session("Cork", 0, EXPERIMENTS["stiffness-patch-rig"][1])
    assert only.press_factor == 1.0 and only.stage_factor != 1.0
    assert all(EXPERIMENTS[n][1].session_stage_spread == 0.0 for n in EXPERIMENTS
               if not n.endswith("-rig"))
