"""What the real PAC's 18-141 Hz level follows: the materials' physics, the trial's time
course, the spectrum's shape (``python -m experiments.sim_texture --physics``).

Label-free on the trials: each material's level (its mean 18-141 Hz log power) is ranked
against the library's documented physical fields; within each trial, over 0.5 s windows
from 1 s after touch-down, the band's log power is correlated with the log PDC (the
press), the 10-18 Hz log power (the stage part below the band) and the 455-1100 Hz log
power (the texture band); on the smooth samples the band's spectrum is read for a peak
(stick-slip rings at a frequency set by the contact's stiffness and the press) or for a
broad floor (friction noise): the largest rise of its density above its log-log line,
where it is, and the line's slope, and whether the peak frequency moves with the press
between trials and between windows; how steady the band is (the loudest tenth of 0.1 s
windows' share of its energy) and how its amplitude follows the PDC. The same on
simulated trials of the shipped simulator for reference.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final

import numpy as np
from biotac_driver_sim.objects import ObjectLibrary
from numpy.typing import NDArray
from scipy import signal, stats
from tactile_common.layout import FRAME_RATE_HZ, PAC, PAC_RATE_HZ, PDC
from tactile_common.recordings import NpzRecording
from texture_features.descriptors import DEFAULT_CONFIG
from texture_features.signals import band_powers

from experiments.sim_sessions import log_press
from experiments.sim_stats import quartiles

FloatArray = NDArray[np.float64]
SMOOTH_MATERIALS: Final[tuple[str, ...]] = (
    "Metal", "Polypropileno", "Polypropileno smooth", "Polypropylene thin", "Paper 1")
"""The smooth samples whose real 18-141 Hz level is among the loudest."""
ROUGH_MATERIALS: Final[tuple[str, ...]] = ("Carpet net", "Cork", "Cotton", "Bath towel")
"""The rough samples whose real level is below the simulated one."""
WINDOW_S: Final[float] = 0.5
START_S: Final[float] = 1.0
"""Windows start after the touch-down and the stage's acceleration."""
BANDS_HZ: Final[dict[str, tuple[float, float]]] = {
    "mid": (18.0, 141.0), "stage": (10.0, 18.0), "texture": (455.0, 1100.0)}
"""Each part's span of the descriptor's PAC log bands (its level: their mean log power)."""


def physical_fields(library: ObjectLibrary, order: Sequence[str]) -> dict[str, FloatArray]:
    """The library's documented physical fields per material, in ``order``."""
    def field(f: Any) -> FloatArray:
        return np.array([float(f(library[m])) for m in order])

    return {
        "kinetic friction": field(lambda o: o.friction.kinetic),
        "static - kinetic": field(lambda o: o.friction.static - o.friction.kinetic),
        "stick-slip": field(lambda o: o.friction.stick_slip),
        "log compliance": field(lambda o: math.log(o.compliance_mm_per_n)),
        "log RMS height": field(lambda o: math.log(math.sqrt(
            o.surface.roughness_um ** 2
            + sum(c.amplitude_um ** 2 / 2 for c in o.surface.components)))),
        "log longest structure": field(lambda o: math.log(max(
            [c.period_mm for c in o.surface.components]
            + [o.surface.correlation_length_mm]))),
        "creep fraction": field(lambda o: o.creep_fraction),
    }


def field_spearman(level: FloatArray, fields: dict[str, FloatArray]) -> dict[str, float]:
    """Spearman rank correlation of each material's level with each field."""
    return {k: float(stats.spearmanr(level, v).statistic) for k, v in fields.items()}


@dataclass(frozen=True)
class TrialBands:
    """One trial's window log powers and its 18-141 Hz spectrum's shape."""

    label: str
    press: float  # log mean PDC 0.3-1 s
    level: float  # the descriptor's 18-141 Hz level: mean log power of its bands, whole trial
    burst: float  # share of the band's energy after 1 s in the loudest tenth of 0.1 s windows
    mid: FloatArray  # per window, log power 18-141 Hz
    stage: FloatArray  # 6-18 Hz
    texture: FloatArray  # 455-1100 Hz
    pdc: FloatArray  # log mean PDC
    window_peak_hz: FloatArray  # per window, the 18-141 Hz spectrum's peak
    peak_hz: float  # peak of the whole sliding part's Welch spectrum in 18-141 Hz
    prominence: float  # that peak's height over the spectrum's log-log line
    slope: float  # log-log slope of the density over 18-141 Hz


def band_columns(edges: Sequence[float], band: tuple[float, float]) -> list[int]:
    """Indices of the bands between ``edges`` that lie inside ``band``."""
    return [k for k in range(len(edges) - 1)
            if edges[k] >= band[0] - 0.5 and edges[k + 1] <= band[1] + 0.5]


def peak_over_slope(f: FloatArray, psd: FloatArray) -> tuple[float, float, float]:
    """(frequency, height over the fit, slope) of a density's largest rise above its
    log-log line: a resonance stands out of a red spectrum, a noise floor does not."""
    lf, lp = np.log(f), np.log(np.maximum(psd, 1e-12))
    slope, icpt = np.polyfit(lf, lp, 1)
    resid = lp - (slope * lf + icpt)
    k = int(np.argmax(resid))
    return float(f[k]), float(math.exp(resid[k])), float(slope)


_MID_SOS: Final[FloatArray] = signal.butter(4, BANDS_HZ["mid"], btype="bandpass",
                                            fs=PAC_RATE_HZ, output="sos")


def burst_share(pac: FloatArray, window_s: float = 0.1) -> float:
    """Share of the 18-141 Hz energy of ``pac`` in its loudest tenth of windows (a steady
    noise about 0.2, intermittent slips towards 1)."""
    x = signal.sosfiltfilt(_MID_SOS, pac)
    w = round(window_s * PAC_RATE_HZ)
    n = x.size // w
    e = np.sort(np.square(x[:n * w]).reshape(n, w).sum(axis=1))[::-1]
    return float(e[:max(1, n // 10)].sum() / max(float(e.sum()), 1e-12))


def trial_level(frames: FloatArray) -> float:
    """The descriptor's 18-141 Hz level of one trial's offset frames: the mean log power of
    its PAC bands in that span, over the whole trial."""
    pac = frames[:, PAC].ravel()
    edges = DEFAULT_CONFIG.pac_band_edges
    power = band_powers(pac - pac.mean(), PAC_RATE_HZ, edges)
    return float(np.log(np.maximum(power, DEFAULT_CONFIG.log_floor))[
        band_columns(edges, BANDS_HZ["mid"])].mean())


def trial_bands(label: str, frames: FloatArray) -> TrialBands:
    """:class:`TrialBands` of one trial's offset frames ``(n, 44)``."""
    pac = frames[:, PAC].ravel()
    pac = pac - pac.mean()
    win = round(WINDOW_S * PAC_RATE_HZ)
    start = round(START_S * PAC_RATE_HZ)
    n = (pac.size - start) // win
    wins = pac[start:start + n * win].reshape(n, win)
    edges = DEFAULT_CONFIG.pac_band_edges
    power = np.log(np.maximum(np.array(
        [band_powers(w, PAC_RATE_HZ, edges) for w in wins]), DEFAULT_CONFIG.log_floor))

    def level(band: str) -> FloatArray:
        return np.asarray(power[:, band_columns(edges, BANDS_HZ[band])].mean(axis=1))

    whole = trial_level(frames)
    lo, hi = BANDS_HZ["mid"]
    f, psd = signal.welch(wins, PAC_RATE_HZ, window="hann", nperseg=win, axis=1)
    sel = (f >= lo) & (f <= hi)
    window_peak = np.array([peak_over_slope(f[sel], p[sel])[0] for p in psd])
    peak, height, slope = peak_over_slope(f[sel], psd.mean(axis=0)[sel])
    pdc_frames = round(WINDOW_S * FRAME_RATE_HZ)
    first = round(START_S * FRAME_RATE_HZ)
    pdc = frames[first:first + n * pdc_frames, PDC].reshape(n, pdc_frames).mean(axis=1)
    return TrialBands(label, log_press(frames), whole, burst_share(pac[start:]),
                      level("mid"), level("stage"), level("texture"),
                      np.log(np.maximum(pdc, 1.0)), window_peak,
                      peak, height, slope)


def real_trial_bands(path: Path) -> list[TrialBands]:
    """:class:`TrialBands` of every real trial (read in place)."""
    rec = NpzRecording.load(path)
    frames = rec.frames.astype(np.float64)
    labels = [str(rec.material_names[m - 1]) for m in rec.material]
    return [trial_bands(labels[i], frames[rec.offsets[i]:rec.offsets[i + 1]])
            for i in range(len(labels))]


def simulated_trial_bands(names: Sequence[str], per_material: int, seed: int,
                          experimental: str = "none") -> list[TrialBands]:
    """:class:`TrialBands` of simulated trials of the tried model ``experimental``."""
    from biotac_driver_sim.flat_slide import sense_flat_slide

    from experiments.compare_real import trial_offsets
    from experiments.sim_experimental import EXPERIMENTS
    from experiments.sim_pac_time import simulated_draws

    sensor, options = EXPERIMENTS[experimental]
    return [trial_bands(d.obj.name, trial_offsets(sense_flat_slide(d, sensor=sensor))[1][0])
            for d in simulated_draws(names, per_material, seed, options)]


def within_trial_r(trials: Sequence[TrialBands], key: str) -> float:
    """Median over the trials of the Pearson r, across a trial's windows, of the 18-141 Hz
    log power with ``key`` (``stage``, ``texture``, ``pdc``); trials whose ``key`` does
    not vary are left out."""
    rs = [float(np.corrcoef(t.mid, getattr(t, key))[0, 1]) for t in trials
          if t.mid.size > 2 and np.ptp(getattr(t, key)) > 0 and np.ptp(t.mid) > 0]
    return float(np.median(rs)) if rs else math.nan


def amplitude_exponent(trials: Sequence[TrialBands]) -> float:
    """Median over the trials of half the least-squares slope, across a trial's windows,
    of the 18-141 Hz log power on the log PDC: the band's amplitude goes as PDC^this."""
    ks = [float(np.polyfit(t.pdc, t.mid, 1)[0]) / 2.0 for t in trials
          if t.mid.size > 2 and np.ptp(t.pdc) > 0.1]
    return float(np.median(ks)) if ks else math.nan


def within_material_spearman(trials: Sequence[TrialBands], x: str, y: str) -> float:
    """Spearman of per-trial ``x`` and ``y`` pooled over materials, each centred on its
    material's mean (what moves together within a material, not across them)."""
    labels = np.array([t.label for t in trials])
    xs = np.array([float(np.mean(getattr(t, x))) for t in trials])
    ys = np.array([float(np.mean(getattr(t, y))) for t in trials])
    for m in np.unique(labels):
        k = labels == m
        xs[k] -= xs[k].mean()
        ys[k] -= ys[k].mean()
    return float(stats.spearmanr(xs, ys).statistic)


def window_peak_follows_pdc(trials: Sequence[TrialBands]) -> float:
    """Median over trials of the Spearman, across windows, of the window's peak frequency
    and its log PDC (a stick-slip peak moves with the press; a noise floor's does not)."""
    rs = [float(stats.spearmanr(t.window_peak_hz, t.pdc).statistic) for t in trials
          if t.pdc.size > 2 and np.ptp(t.pdc) > 0 and np.ptp(t.window_peak_hz) > 0]
    return float(np.median(rs)) if rs else math.nan


def material_level(trials: Sequence[TrialBands], order: Sequence[str]) -> FloatArray:
    """Each material's mean over its trials of the descriptor's 18-141 Hz level."""
    return np.array([np.mean([t.level for t in trials if t.label == m]) for m in order])


def summary(trials: Sequence[TrialBands], library: ObjectLibrary, order: Sequence[str]
            ) -> dict[str, Any]:
    """The field correlations, the within-trial correlations and the smooth samples'
    spectrum shape of one set of trials."""
    smooth = [t for t in trials if t.label in SMOOTH_MATERIALS]
    level = material_level(trials, order)
    return {
        "level": dict(zip(order, map(float, level), strict=True)),
        "spearman_fields": field_spearman(level, physical_fields(library, order)),
        "within_trial_r": {k: within_trial_r(trials, k) for k in ("pdc", "stage", "texture")},
        "within_trial_r_smooth": {k: within_trial_r(smooth, k)
                                  for k in ("pdc", "stage", "texture")},
        "amplitude_exponent": amplitude_exponent(trials),
        "amplitude_exponent_smooth": amplitude_exponent(smooth),
        "smooth_mid_vs_press": within_material_spearman(smooth, "press", "level"),
        "rough_mid_vs_press": within_material_spearman(
            [t for t in trials if t.label in ROUGH_MATERIALS], "press", "level"),
        "burst": {m: float(np.median([t.burst for t in trials if t.label == m]))
                  for m in order},
        "smooth_peak_vs_press": within_material_spearman(smooth, "press", "peak_hz"),
        "smooth_window_peak_vs_pdc": window_peak_follows_pdc(smooth),
        "smooth_shape": {m: {
            "peak_hz": float(np.median([t.peak_hz for t in trials if t.label == m])),
            "prominence": float(np.median([t.prominence for t in trials if t.label == m])),
            "slope": float(np.median([t.slope for t in trials if t.label == m]))}
            for m in SMOOTH_MATERIALS},
    }


def physics_report(real: dict[str, Any], sim: dict[str, Any]) -> str:
    """The printed tables, real against simulated."""
    lines = ["| physical field | Spearman with the 18-141 Hz level, real | simulated |",
             "|---|---|---|"]
    for k, v in real["spearman_fields"].items():
        lines.append(f"| {k} | {v:+.2f} | {sim['spearman_fields'][k]:+.2f} |")
    lines += ["| within a trial, r of the 18-141 Hz log power with | real all | real smooth "
              "| sim all | sim smooth |", "|---|---|---|---|---|"]
    for k in ("pdc", "stage", "texture"):
        lines.append(f"| {k} | {real['within_trial_r'][k]:+.2f} | "
                     f"{real['within_trial_r_smooth'][k]:+.2f} | "
                     f"{sim['within_trial_r'][k]:+.2f} | {sim['within_trial_r_smooth'][k]:+.2f} |")
    lines.append("18-141 Hz amplitude ~ PDC^k within a trial, k: real "
                 f"{real['amplitude_exponent']:.2f} "
                 f"(smooth {real['amplitude_exponent_smooth']:.2f}), sim "
                 f"{sim['amplitude_exponent']:.2f} (smooth {sim['amplitude_exponent_smooth']:.2f})")
    for k, text in (("smooth_mid_vs_press", "smooth: level vs the trial's press"),
                    ("rough_mid_vs_press", "rough: level vs the trial's press"),
                    ("smooth_peak_vs_press", "smooth: peak frequency vs the trial's press"),
                    ("smooth_window_peak_vs_pdc", "smooth: window peak vs window PDC")):
        lines.append(f"{text} (Spearman, within material): real {real[k]:+.2f}, "
                     f"sim {sim[k]:+.2f}")
    lines += ["| smooth material | peak Hz real | sim | peak over the line real | sim | "
              "log-log slope real | sim |", "|---|---|---|---|---|---|---|"]
    for m in SMOOTH_MATERIALS:
        r, s = real["smooth_shape"][m], sim["smooth_shape"][m]
        lines.append(f"| {m} | {r['peak_hz']:.0f} | {s['peak_hz']:.0f} | "
                     f"{r['prominence']:.1f} | {s['prominence']:.1f} | "
                     f"{r['slope']:+.2f} | {s['slope']:+.2f} |")
    lines += ["| material | level real | sim | loudest tenth's share real | sim |",
              "|---|---|---|---|---|"]
    for m, v in real["level"].items():
        lines.append(f"| {m} | {v:.2f} | {sim['level'][m]:.2f} | {real['burst'][m]:.2f} | "
                     f"{sim['burst'][m]:.2f} |")
    return "\n".join(lines)


STIFFNESS_EXPONENT: Final[float] = 1.0 / 3.0
"""Hertz: a contact's normal stiffness goes as the cube root of its force."""
FIT_STAGE_LEVELS: Final[tuple[float, ...]] = (0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.5)


def quartile_cost(sim: Sequence[float], real: Sequence[float]) -> float:
    """Sum of squared differences of the pooled quartiles of two samples."""
    return float(np.sum(np.square(np.subtract(quartiles(sim), quartiles(real)))))


def fit_stage_level(path: Path, per_material: int, seed: int,
                    exponent: float = STIFFNESS_EXPONENT,
                    levels: Sequence[float] = FIT_STAGE_LEVELS,
                    patch: bool = False, vibration_gain: float | None = None,
                    pac_noise_counts: float | None = None, through: bool = False
                    ) -> list[dict[str, float]]:
    """The stage level with the stage passed on through the contact's stiffness
    (``stage_stiffness_exponent`` = ``exponent``, 0: following the fingertip's creep; with
    ``patch`` the fine roughness averaged over the contact patch too, with ``through`` the
    stage's vibration passed on through the sample), fitted on the calibration half without labels:
    the pooled quartiles of the trials' 18-141 Hz level against the real ones of the same
    materials; the same draws at every level; ``vibration_gain`` and ``pac_noise_counts``
    in place of the shipped ones if given. Best first."""
    import dataclasses

    from biotac_driver_sim.flat_slide import FLAT_SLIDE_SENSOR, sense_flat_slide
    from biotac_driver_sim.objects import materials_library

    from experiments.compare_real import trial_offsets
    from experiments.sim_experimental import EXPERIMENTS
    from experiments.sim_pac_time import simulated_draws
    from experiments.sim_stats import split

    names = split(materials_library())[0]
    real = [level for _, level in real_trial_levels(path, names)]
    options = dataclasses.replace(EXPERIMENTS["none"][1], stage_stiffness_exponent=exponent,
                                  fine_patch_averaging=patch, stage_through_sample=through)
    draws = simulated_draws(names, per_material, seed, options)
    base = FLAT_SLIDE_SENSOR.replace(
        vibration_gain=vibration_gain or FLAT_SLIDE_SENSOR.vibration_gain,
        pac_noise_counts=pac_noise_counts or FLAT_SLIDE_SENSOR.pac_noise_counts)
    rows = []
    for level in levels:
        sensor = base.replace(stage_fluctuation=level)
        sim = [trial_level(trial_offsets(sense_flat_slide(d, sensor=sensor))[1][0])
               for d in draws]
        q = np.percentile(sim, [25, 50, 75])
        rows.append({"stage_fluctuation": level, "cost": quartile_cost(sim, real),
                     "q1": float(q[0]), "median": float(q[1]), "q3": float(q[2])})
    rq = np.percentile(real, [25, 50, 75])
    rows.append({"stage_fluctuation": math.nan, "cost": 0.0, "q1": float(rq[0]),
                 "median": float(rq[1]), "q3": float(rq[2])})
    return sorted(rows, key=lambda r: r["cost"])


def real_trial_levels(path: Path, names: Sequence[str]) -> list[tuple[str, float]]:
    """(material, 18-141 Hz level) of every real trial of the materials ``names``."""
    rec = NpzRecording.load(path)
    frames = rec.frames.astype(np.float64)
    labels = [str(rec.material_names[m - 1]) for m in rec.material]
    return [(labels[i], trial_level(frames[rec.offsets[i]:rec.offsets[i + 1]]))
            for i in range(len(labels)) if labels[i] in names]


SESSION_STAGE_STEP: Final[float] = 0.3
"""Log stage factor either side of 1 at which the level's response to it is measured."""


def session_stage_spread(real: FloatArray, sim: FloatArray, slope: FloatArray,
                         noise_var: float) -> dict[str, float]:
    """The session stage factor's log SD from per-material 18-141 Hz levels: the variance
    across materials of the real level about the simulated one (each about its mean), less
    the trial-sampling ``noise_var`` of the two means, over the mean square of each
    material's ``slope`` (d level / d log stage factor); also the spread that only tops the
    simulated level's variance up to the real one (``topping_up``)."""
    d = (real - real.mean()) - (sim - sim.mean())
    gain = float(np.mean(np.square(slope)))
    unexplained = max(float(np.var(d, ddof=1)) - noise_var, 0.0)
    missing = max(float(np.var(real, ddof=1) - np.var(sim, ddof=1)), 0.0)
    return {"spread": math.sqrt(unexplained / gain), "topping_up": math.sqrt(missing / gain),
            "unexplained_var": unexplained, "real_var": float(np.var(real, ddof=1)),
            "sim_var": float(np.var(sim, ddof=1)), "mean_slope": float(np.mean(slope))}


def fit_session_stage(path: Path, per_material: int, seed: int, experimental: str
                      ) -> dict[str, float]:
    """:func:`session_stage_spread` of the tried model ``experimental`` (its session stage
    off) on the calibration half without labels: the real blocks' levels against the same
    materials simulated, the slope from the same draws at stage factors ``exp(±step)``."""
    import dataclasses

    from biotac_driver_sim.flat_slide import sense_flat_slide
    from biotac_driver_sim.objects import materials_library

    from experiments.compare_real import trial_offsets
    from experiments.sim_experimental import EXPERIMENTS
    from experiments.sim_pac_time import simulated_draws
    from experiments.sim_stats import split

    names = split(materials_library())[0]
    real = real_trial_levels(path, names)
    sensor, options = EXPERIMENTS[experimental]
    options = dataclasses.replace(options, session_stage_spread=0.0)
    draws = simulated_draws(names, per_material, seed, options)

    def levels(factor: float) -> FloatArray:
        return np.array([trial_level(trial_offsets(sense_flat_slide(
            dataclasses.replace(d, stage_factor=d.stage_factor * factor), sensor=sensor))[1][0])
            for d in draws])

    base, up, down = (levels(math.exp(h)) for h in (0.0, SESSION_STAGE_STEP,
                                                    -SESSION_STAGE_STEP))
    sim_labels = np.array([d.obj.name for d in draws])
    real_labels = np.array([m for m, _ in real])
    real_levels = np.array([v for _, v in real])
    mean = {k: np.array([x[lab == m].mean() for m in names])
            for k, x, lab in (("real", real_levels, real_labels), ("sim", base, sim_labels),
                              ("slope", (up - down) / (2 * SESSION_STAGE_STEP), sim_labels))}
    noise = float(np.mean([x[lab == m].var(ddof=1) / (lab == m).sum()
                           for x, lab in ((real_levels, real_labels), (base, sim_labels))
                           for m in names]) * 2)
    return session_stage_spread(mean["real"], mean["sim"], mean["slope"], noise)
