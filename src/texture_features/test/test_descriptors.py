"""Descriptor core against textbook computations, invariances and edge cases."""

import math
from dataclasses import replace
from itertools import combinations, pairwise

import numpy as np
import pytest
import scipy.signal
from hypothesis import given, settings
from hypothesis import strategies as st
from tactile_common.layout import ELECTRODES, N_COLUMNS, PAC, PDC, TAC, TDC
from texture_features.descriptors import (
    BLOCKS,
    DEFAULT_BLOCKS,
    DEFAULT_CONFIG,
    PAPER_BLOCKS,
    DescriptorConfig,
    DescriptorExtractor,
    block_names,
    block_of_names,
    compute_descriptor,
    descriptor_names,
)
from texture_features.errors import ConfigError, WindowError
from texture_features.signals import band_powers, hjorth, pearson, percentiles

ALL = DescriptorConfig(blocks=BLOCKS)
FS = 100.0
FS_PAC = 2200.0
TOL = {"rtol": 1e-9, "atol": 1e-9}


# ------------------------------------------------------------ textbook pieces


def tb_var(s):
    m = sum(s) / len(s)
    return sum((v - m) ** 2 for v in s) / len(s)


def tb_diff(s, fs):
    return [(s[i + 1] - s[i]) * fs for i in range(len(s) - 1)]


def tb_hjorth(s, fs):
    """Hjorth (1970) with plain Python arithmetic."""
    s = [float(v) for v in s]
    d1 = tb_diff(s, fs)
    d2 = tb_diff(d1, fs)
    a = tb_var(s)
    m = math.sqrt(tb_var(d1) / a)
    m1 = math.sqrt(tb_var(d2) / tb_var(d1))
    return a, m, m1 / m


def tb_percentile(s, q):
    xs = sorted(float(v) for v in s)
    pos = q / 100 * (len(xs) - 1)
    lo = math.floor(pos)
    hi = min(lo + 1, len(xs) - 1)
    return xs[lo] + (xs[hi] - xs[lo]) * (pos - lo)


def tb_pearson(a, b):
    ma, mb = sum(a) / len(a), sum(b) / len(b)
    sab = sum((x - ma) * (y - mb) for x, y in zip(a, b, strict=True))
    saa = sum((x - ma) ** 2 for x in a)
    sbb = sum((y - mb) ** 2 for y in b)
    return sab / math.sqrt(saa * sbb)


def tb_band_powers(x, fs, edges):
    """One-sided periodic-Hann periodogram by an explicit DFT, summed per band times df."""
    x = np.asarray(x, float)
    n = x.size
    k = np.arange(n)
    w = 0.5 - 0.5 * np.cos(2 * np.pi * k / n)
    xw = (x - x.mean()) * w
    freqs = np.arange(n // 2 + 1) * fs / n
    dft = np.exp(-2j * np.pi * np.outer(np.arange(n // 2 + 1), k) / n) @ xw
    psd = np.abs(dft) ** 2 / (fs * np.sum(w**2))
    psd[1 : (n + 1) // 2] *= 2
    out = []
    for b in range(len(edges) - 1):
        last = b == len(edges) - 2
        sel = (freqs >= edges[b]) & ((freqs <= edges[b + 1]) if last else (freqs < edges[b + 1]))
        out.append(psd[sel].sum() * fs / n)
    return np.array(out)


def tb_finger_blocks(f, cfg):
    """Textbook value of every per-finger block for one finger's frames (n, 44)."""
    lf = cfg.log_floor
    pac = f[:, PAC].reshape(-1)
    ele = f[:, ELECTRODES]
    pdc = f[:, PDC]
    k = min(cfg.level_edge_frames, f.shape[0])

    def hj(s, fs):
        a, m, c = tb_hjorth(s, fs)
        return [math.log(a + lf), m, c]

    per_ele = [tb_hjorth(ele[:, e], FS) for e in range(19)]
    ele_mean = ele.mean(axis=1)
    env = np.sqrt(((f[:, PAC] - pac.mean()) ** 2).mean(axis=1))
    log_act = [math.log(a + lf) for a, _, _ in per_ele]

    def edge(s):
        return float(np.mean(s[-k:]) - np.mean(s[:k]))

    def mean_abs_rate(s, fs):
        d = np.abs(np.diff(s, axis=0)) * fs
        return math.log(float(d.mean()) + lf)

    return {
        "pac_hjorth": hj(pac, FS_PAC),
        "electrode_hjorth": [
            float(np.mean(log_act)),
            float(np.mean([m for _, m, _ in per_ele])),
            float(np.mean([c for _, _, c in per_ele])),
        ],
        "electrode_mean_hjorth": hj(ele_mean, FS),
        "pdc_hjorth": hj(pdc, FS),
        "pac_envelope_hjorth": hj(env, FS),
        "pac_bands": [math.log(p + lf) for p in tb_band_powers(pac, FS_PAC, cfg.pac_band_edges_hz)],
        "pdc_levels": [
            tb_percentile(pdc, 50) - tb_percentile(pdc, 5),
            tb_percentile(pdc, 95) - tb_percentile(pdc, 5),
            edge(pdc),
        ],
        "electrode_levels": [
            tb_percentile(ele[:, e], 95) - tb_percentile(ele[:, e], 5) for e in range(19)
        ],
        "electrode_activity_pattern": [a - float(np.mean(log_act)) for a in log_act],
        "derivatives": [
            mean_abs_rate(pac, FS_PAC),
            mean_abs_rate(pdc, FS),
            mean_abs_rate(ele, FS),
        ],
        "thermal": [
            edge(f[:, TDC]),
            tb_percentile(f[:, TDC], 95) - tb_percentile(f[:, TDC], 5),
            edge(f[:, TAC]),
            tb_percentile(f[:, TAC], 95) - tb_percentile(f[:, TAC], 5),
        ],
    }


def tb_descriptor(window, cfg):
    per = [tb_finger_blocks(window[:, i, :], cfg) for i in range(window.shape[1])]
    out = []
    for block in cfg.blocks:
        if block == "cross_finger":
            pairs = list(combinations(range(window.shape[1]), 2))
            if not pairs:
                out += [0.0, 0.0]
                continue
            em = [window[:, i, ELECTRODES].mean(axis=1) for i in range(window.shape[1])]
            env = []
            for i in range(window.shape[1]):
                p = window[:, i, PAC]
                env.append(np.sqrt(((p - p.mean()) ** 2).mean(axis=1)))
            out.append(np.mean([tb_pearson(list(em[i]), list(em[j])) for i, j in pairs]))
            out.append(np.mean([tb_pearson(list(env[i]), list(env[j])) for i, j in pairs]))
        else:
            out += list(np.mean([p[block] for p in per], axis=0))
    return np.array(out)


def random_window(rng, n_frames=60, n_fingers=2):
    """Random non-flat window in counts with some structure (drift + noise)."""
    t = np.arange(n_frames)[:, None, None]
    w = rng.normal(0.0, 5.0, size=(n_frames, n_fingers, N_COLUMNS))
    w += 0.3 * t * rng.normal(size=(1, n_fingers, N_COLUMNS))
    w[:, :, PAC] += rng.normal(0, 30.0, size=(n_frames, n_fingers, 22))
    return w


# ------------------------------------------------------------------ tests


@pytest.mark.parametrize("n", [3, 10, 257])
def test_hjorth_matches_textbook(n):
    rng = np.random.default_rng(n)
    s = rng.normal(size=n) * 7 + np.cumsum(rng.normal(size=n))
    got = hjorth(s, 2200.0)
    np.testing.assert_allclose(got, tb_hjorth(list(s), 2200.0), **TOL)


def test_hjorth_of_sine_is_its_frequency():
    # mobility of a sampled sine is (2 fs) sin(pi f / fs): a known closed form
    fs, f0 = 2200.0, 50.0
    s = np.sin(2 * np.pi * f0 * np.arange(22000) / fs)
    _, m, c = hjorth(s, fs)
    assert m == pytest.approx(2 * fs * math.sin(math.pi * f0 / fs), rel=1e-3)
    assert c == pytest.approx(1.0, abs=1e-3)


def test_percentiles_match_textbook():
    rng = np.random.default_rng(1)
    x = rng.normal(size=(4, 37))
    qs = (5.0, 50.0, 95.0)
    got = percentiles(x, qs)
    want = np.array([[tb_percentile(row, q) for row in x] for q in qs])
    np.testing.assert_allclose(got, want, **TOL)
    np.testing.assert_allclose(percentiles(x[0], qs), want[:, 0], **TOL)


def test_pearson_matches_textbook_and_is_zero_for_flat():
    rng = np.random.default_rng(2)
    a, b = rng.normal(size=50), rng.normal(size=50)
    assert pearson(a, b) == pytest.approx(tb_pearson(list(a), list(b)), abs=1e-12)
    assert pearson(a, np.full(50, 3.0)) == 0.0


@pytest.mark.parametrize("n", [220, 221, 17600])
def test_band_powers_match_explicit_dft_and_scipy(n):
    rng = np.random.default_rng(n)
    x = rng.normal(size=n) + 3.0
    edges = DEFAULT_CONFIG.pac_band_edges_hz
    got = band_powers(x, FS_PAC, edges)
    if n < 1000:
        np.testing.assert_allclose(got, tb_band_powers(x, FS_PAC, edges), **TOL)
    f, p = scipy.signal.periodogram(x, FS_PAC, window="hann", detrend="constant")
    df = f[1] - f[0]
    want = [
        p[(f >= lo) & ((f <= hi) if k == len(edges) - 2 else (f < hi))].sum() * df
        for k, (lo, hi) in enumerate(pairwise(edges))
    ]
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12)


def test_band_powers_sum_to_variance_for_broadband_signal():
    # Parseval: bands covering (0, Nyquist] hold the variance (Hann-windowed estimate)
    rng = np.random.default_rng(3)
    x = rng.normal(0, 2.0, size=22000)
    p = band_powers(x, FS_PAC, np.array([FS_PAC / 22000, FS_PAC / 2]))
    assert p[0] == pytest.approx(4.0, rel=0.05)


@pytest.mark.parametrize("n_fingers", [1, 2, 3, 5])
def test_every_block_matches_textbook(n_fingers):
    rng = np.random.default_rng(10 + n_fingers)
    w = random_window(rng, n_frames=40, n_fingers=n_fingers)
    got = compute_descriptor(w, ALL)
    np.testing.assert_allclose(got, tb_descriptor(w, ALL), **TOL)


def test_default_config_matches_textbook_on_integer_counts():
    rng = np.random.default_rng(4)
    w = np.rint(np.abs(random_window(rng, n_frames=80, n_fingers=2)))
    np.testing.assert_allclose(compute_descriptor(w), tb_descriptor(w, DEFAULT_CONFIG), **TOL)


def test_invariant_to_constant_offset_per_channel():
    rng = np.random.default_rng(5)
    w = np.rint(np.abs(random_window(rng, n_frames=200, n_fingers=2)))
    offsets = np.empty((1, 2, N_COLUMNS))
    for i in range(2):
        offsets[0, i, TDC] = rng.uniform(1500, 2500)
        offsets[0, i, TAC] = rng.uniform(1500, 2500)
        offsets[0, i, PDC] = rng.uniform(2000, 3000)
        offsets[0, i, PAC] = rng.uniform(1900, 2100)  # one physical channel
        offsets[0, i, ELECTRODES] = rng.uniform(2000, 3300, size=19)
    base = compute_descriptor(w, ALL)
    np.testing.assert_allclose(compute_descriptor(w + offsets, ALL), base, **TOL)
    np.testing.assert_allclose(compute_descriptor(w + 2048.0, ALL), base, **TOL)
    np.testing.assert_allclose(compute_descriptor(w - 500.0, ALL), base, **TOL)


@pytest.mark.parametrize("n_frames", [1, 2, 3, 5])
@pytest.mark.parametrize("value", [0.0, 2048.0, 0.1])
def test_flat_and_short_windows_are_finite(n_frames, value):
    w = np.full((n_frames, 2, N_COLUMNS), value)
    d = compute_descriptor(w, ALL)
    assert d.shape == (len(descriptor_names(ALL)),)
    assert np.isfinite(d).all()
    floor = math.log(ALL.log_floor)
    names = descriptor_names(ALL)
    assert d[names.index("pac_log_activity")] == pytest.approx(floor)
    assert d[names.index("pac_mobility")] == 0.0
    assert d[names.index("cross_finger_electrode_mean_corr")] == 0.0


def test_short_random_windows_are_finite():
    rng = np.random.default_rng(6)
    for n in (1, 2, 3):
        d = compute_descriptor(random_window(rng, n_frames=n, n_fingers=3), ALL)
        assert np.isfinite(d).all()


def test_ramp_and_parabola_give_zero_not_nan():
    # ramp: s' constant, so mobility 0; parabola: s'' constant, so M(s') = 0 and complexity 0
    names = descriptor_names(ALL)
    t = np.arange(50.0)
    for signal, mobility_positive in ((3.0 * t, False), (0.5 * t**2, True)):
        w = np.zeros((50, 1, N_COLUMNS))
        w[:, 0, PDC] = signal
        d = compute_descriptor(w, ALL)
        assert np.isfinite(d).all()
        assert (d[names.index("pdc_mobility")] > 0) == mobility_positive
        assert d[names.index("pdc_complexity")] == 0.0


@settings(max_examples=25, deadline=None)
@given(
    n_frames=st.integers(1, 30),
    n_fingers=st.integers(1, 5),
    scale=st.sampled_from([0.0, 1e-6, 1.0, 1e3]),
    seed=st.integers(0, 2**16),
)
def test_any_window_gives_finite_values(n_frames, n_fingers, scale, seed):
    rng = np.random.default_rng(seed)
    w = rng.normal(size=(n_frames, n_fingers, N_COLUMNS)) * scale + 2000.0
    assert np.isfinite(compute_descriptor(w, ALL)).all()


def test_names_match_values_and_are_unique():
    for cfg in (DEFAULT_CONFIG, ALL, DescriptorConfig(blocks=("pac_bands",), pac_bands=5)):
        names = descriptor_names(cfg)
        d = compute_descriptor(random_window(np.random.default_rng(7)), cfg)
        assert len(names) == d.size == len(block_of_names(cfg))
        assert len(set(names)) == len(names)
    assert len(block_names("pac_bands", replace(DEFAULT_CONFIG, pac_bands=7))) == 7


def test_dimension_independent_of_finger_count_and_order():
    rng = np.random.default_rng(8)
    w5 = random_window(rng, n_frames=30, n_fingers=5)
    dims = {compute_descriptor(w5[:, :k], ALL).size for k in range(1, 6)}
    assert dims == {len(descriptor_names(ALL))}
    # which fingers slide does not matter, nor their order in the window
    a = compute_descriptor(w5[:, [1, 3]], ALL)
    b = compute_descriptor(w5[:, [3, 1]], ALL)
    np.testing.assert_allclose(a, b, **TOL)


def test_per_finger_blocks_are_finger_means():
    rng = np.random.default_rng(9)
    w = random_window(rng, n_frames=30, n_fingers=2)
    cfg = DescriptorConfig(blocks=tuple(b for b in BLOCKS if b != "cross_finger"))
    both = compute_descriptor(w, cfg)
    each = [compute_descriptor(w[:, [i]], cfg) for i in range(2)]
    np.testing.assert_allclose(both, np.mean(each, axis=0), **TOL)


def test_cross_finger_correlation_of_identical_fingers_is_one():
    rng = np.random.default_rng(11)
    w = random_window(rng, n_frames=30, n_fingers=1)
    cfg = DescriptorConfig(blocks=("cross_finger",))
    np.testing.assert_allclose(compute_descriptor(np.concatenate([w, w], axis=1), cfg), [1, 1])
    np.testing.assert_allclose(compute_descriptor(w, cfg), [0, 0])


def test_default_blocks_contain_the_paper_blocks_and_stay_small():
    assert set(PAPER_BLOCKS) <= set(DEFAULT_BLOCKS)
    assert 10 <= len(descriptor_names()) <= 100


@pytest.mark.parametrize(
    ("window", "message"),
    [
        (np.zeros((0, 1, N_COLUMNS)), "empty window"),
        (np.zeros((10, 44)), "expected shape"),
        (np.zeros((10, 1, 43)), "expected shape"),
        (np.zeros((10, 6, N_COLUMNS)), "1 to 5 fingers"),
        (np.full((10, 1, N_COLUMNS), np.nan), "NaN"),
        ([["a"]], "not a numeric array"),
    ],
)
def test_bad_windows_raise_naming_context(window, message):
    with pytest.raises(WindowError, match=f"trial 7: .*{message}"):
        compute_descriptor(window, context="trial 7")


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"blocks": ()}, "at least one block"),
        ({"blocks": ("pac_hjorth", "nope")}, "unknown descriptor block"),
        ({"blocks": ("pac_hjorth", "pac_hjorth")}, "listed twice: 'pac_hjorth'"),
        ({"pac_bands": 0}, "pac_bands"),
        ({"pac_band_high_hz": 5000.0}, "Nyquist"),
        ({"log_floor": 0.0}, "log_floor"),
        ({"frame_rate_hz": -1.0}, "frame_rate_hz"),
        ({"level_edge_frames": 0}, "level_edge_frames"),
    ],
)
def test_bad_config_raises(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        DescriptorConfig(**kwargs)


def test_config_orders_blocks_canonically():
    cfg = DescriptorConfig(blocks=("cross_finger", "pac_hjorth"))
    assert cfg.blocks == ("pac_hjorth", "cross_finger")
    assert descriptor_names(cfg)[0] == "pac_log_activity"


def test_extractor_transform_many():
    rng = np.random.default_rng(12)
    ext = DescriptorExtractor()
    ws = [random_window(rng, n_frames=20, n_fingers=k) for k in (1, 2)]
    x = ext.transform_many(ws)
    assert x.shape == (2, ext.dim)
    np.testing.assert_allclose(x[1], compute_descriptor(ws[1]), **TOL)
    assert ext.transform_many([]).shape == (0, ext.dim)
