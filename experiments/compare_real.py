"""Side-by-side comparison of simulated and real BioTac sliding signals (docs/simulator.md).

Run from the project root::

    python -m experiments.compare_real --out docs/figures

(with ``src/biotac_driver_sim`` on ``PYTHONPATH`` or the package installed; needs
matplotlib). The real data are read in place from
``../shared/datasets/biotac_slide_20_50`` (override with ``--data``). They are
baseline-subtracted, non-negative offsets of one fingertip sliding over flat materials,
so the simulator's sliding fingers are put through the same processing before
comparing: each channel minus its resting level, then the absolute value
(``|x - rest|``). Shapes and deltas are compared, never absolute levels.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final

import numpy as np
from biotac_driver_sim.objects import ObjectLibrary, shipped_library
from biotac_driver_sim.sensor import HandSensors
from biotac_driver_sim.synthesis import DEFAULT_CONFIG, Trial, generate_trial
from numpy.typing import NDArray
from scipy import signal
from tactile_common.layout import ELECTRODES, FINGERS, PAC, PAC_RATE_HZ, PDC
from tactile_common.recordings import NpzRecording, RecordingError

DEFAULT_DATA: Final[Path] = (
    Path(__file__).resolve().parents[1].parent / "shared" / "datasets" / "biotac_slide_20_50"
)
WELCH_SEGMENT: Final[int] = 512
BANDS_HZ: Final[tuple[tuple[float, float], ...]] = ((0.0, 10.0), (10.0, 100.0), (100.0, 1100.0))


@dataclass
class TrialStats:
    """Per-trial numbers of one fingertip, all from baseline-subtracted offsets."""

    label: str
    pac_rms: float
    pac_mean_hz: float
    band_fraction: NDArray[np.float64]
    psd: NDArray[np.float64]
    pdc_delta: float
    electrode_delta: NDArray[np.float64]
    electrode_mean_std: float


def _stats(label: str, pac: NDArray[np.float64], pdc: NDArray[np.float64],
           ele: NDArray[np.float64]) -> tuple[TrialStats, NDArray[np.float64]]:
    """Numbers of one window: ``pac`` (n*22,) 2.2 kHz, ``pdc`` (n,), ``ele`` (n, 19)."""
    x = pac - pac.mean()
    freqs, psd = signal.welch(x, fs=PAC_RATE_HZ, nperseg=WELCH_SEGMENT)
    total = float(psd.sum()) or 1.0
    bands = np.array([psd[(freqs >= lo) & (freqs < hi)].sum() / total for lo, hi in BANDS_HZ])
    stats = TrialStats(
        label=label,
        pac_rms=float(x.std()),
        pac_mean_hz=float((freqs * psd).sum() / total),
        band_fraction=bands,
        psd=psd,
        pdc_delta=float(np.median(pdc)),
        electrode_delta=np.median(ele, axis=0),
        electrode_mean_std=float(ele.mean(axis=1).std()),
    )
    return stats, freqs


def real_trials(data_dir: Path
                ) -> tuple[list[TrialStats], list[NDArray[np.float64]], tuple[str, ...]]:
    """Stats of every real trial, the raw frames of each, and the material names (a
    damaged file is refused with a ``RecordingError`` naming it)."""
    path = data_dir / "biotac_slide_20_50.npz"
    if not path.is_file():
        raise FileNotFoundError(f"real dataset not found at {path} (use --data)")
    recording = NpzRecording.load(path)
    frames = recording.frames.astype(np.float64)
    offsets, material, names = recording.offsets, recording.material, recording.material_names
    out, raw = [], []
    for i in range(len(offsets) - 1):
        t = frames[offsets[i] : offsets[i + 1]]
        stats, _ = _stats(str(names[material[i] - 1]), t[:, PAC].ravel(), t[:, PDC],
                          t[:, ELECTRODES])
        out.append(stats)
        raw.append(t)
    return out, raw, names


def simulated_trials(
    library: ObjectLibrary, names: Sequence[str], per_object: int, seed: int,
    generate: Callable[..., Trial] = generate_trial,
) -> tuple[list[TrialStats], list[tuple[NDArray[np.float64], NDArray[np.float64]]]]:
    """Stats of simulated trials made by ``generate(obj, rng)`` (see :func:`trial_offsets`)
    and their (offsets, signed deltas) frames."""
    rng = np.random.default_rng(seed)
    out, raw = [], []
    for name in names:
        for _ in range(per_object):
            stats, frames = trial_offsets(generate(library[name], rng))
            out.append(stats)
            raw.append(frames)
    return out, raw


def trial_offsets(
    trial: Trial, hand_seed: int = DEFAULT_CONFIG.hand_seed
) -> tuple[TrialStats, tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """Stats of a simulated trial's first sliding finger processed like the real data
    (``|x - resting level|``), and its (offsets, signed deltas) frames."""
    hand = HandSensors.from_seed(hand_seed)
    f = FINGERS.index(trial.sliding_fingers[0])
    rest = hand.resting[f] + trial.parameters.drift.offset[f]
    signed = trial.frames[:, f, :].astype(np.float64) - rest
    offsets = np.abs(signed)
    stats, _ = _stats(trial.object_name, offsets[:, PAC].ravel(), offsets[:, PDC],
                      offsets[:, ELECTRODES])
    return stats, (offsets, signed)


TRIAL_STATISTICS: Final[tuple[tuple[str, Callable[[TrialStats], float]], ...]] = (
    ("PAC RMS of offsets (counts)", lambda t: t.pac_rms),
    ("PAC mean frequency (Hz)", lambda t: t.pac_mean_hz),
    *(
        (f"PAC power fraction {lo:g}-{hi:g} Hz", lambda t, i=i: float(t.band_fraction[i]))
        for i, (lo, hi) in enumerate(BANDS_HZ)
    ),
    ("PDC contact delta (counts)", lambda t: t.pdc_delta),
    ("largest electrode delta (counts)", lambda t: float(t.electrode_delta.max())),
    ("electrodes with delta > 20 counts", lambda t: float((t.electrode_delta > 20).sum())),
    ("std of electrode mean over the trial (counts)", lambda t: t.electrode_mean_std),
)
"""The per-trial statistics of the comparison table: (name, value of one trial)."""


def _median_iqr(values: Sequence[float] | NDArray[np.float64]) -> str:
    q1, q2, q3 = np.percentile(np.asarray(values, dtype=np.float64), [25, 50, 75])
    return f"{q2:.3g} [{q1:.3g}, {q3:.3g}]"


def _class_cv(stats: Sequence[TrialStats], key: str) -> float:
    """Median over classes of the coefficient of variation of ``key`` across trials."""
    by_label: dict[str, list[float]] = {}
    for s in stats:
        by_label.setdefault(s.label, []).append(float(getattr(s, key)))
    cvs = [np.std(v) / np.mean(v) for v in by_label.values() if np.mean(v) > 0]
    return float(np.median(cvs))


def _between_over_within(stats: Sequence[TrialStats]) -> float:
    """Spread of class means of log PAC power over the mean within-class spread."""
    by_label: dict[str, list[float]] = {}
    for s in stats:
        by_label.setdefault(s.label, []).append(float(np.log(s.pac_rms**2 + 1e-9)))
    means = [np.mean(v) for v in by_label.values()]
    within = np.mean([np.std(v) for v in by_label.values()])
    return float(np.std(means) / within)


def summary(real: Sequence[TrialStats], sim: Sequence[TrialStats]) -> list[tuple[str, str, str]]:
    """(quantity, real, simulated) rows, medians with inter-quartile ranges."""
    rows: list[tuple[str, str, str]] = []

    def add(name: str, fn: Any) -> None:
        rows.append((name, fn(real), fn(sim)))

    for name, value in TRIAL_STATISTICS:
        add(name, lambda s, value=value: _median_iqr([value(t) for t in s]))
    add("within-class CV of PAC RMS", lambda s: f"{_class_cv(s, 'pac_rms'):.2f}")
    add("within-class CV of PDC delta", lambda s: f"{_class_cv(s, 'pdc_delta'):.2f}")
    add("class spread / within-class spread, log PAC power",
        lambda s: f"{_between_over_within(s):.2f}")
    return rows


def make_figures(
    out_dir: Path,
    freqs: NDArray[np.float64],
    real: Sequence[TrialStats],
    real_raw: Sequence[NDArray[np.float64]],
    sim: Sequence[TrialStats],
    sim_raw: Sequence[tuple[NDArray[np.float64], NDArray[np.float64]]],
    sim_flat_labels: set[str],
) -> list[Path]:
    """Write the four comparison figures; returns their paths."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise SystemExit(f"compare_real needs matplotlib: {exc}") from exc
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []

    # 1. raw traces, same axes: one real trial and one simulated flat-object trial
    real_pick = next(i for i, s in enumerate(real) if s.label == "Cork")
    sim_pick = next(i for i, s in enumerate(sim) if s.label == "paper box")
    fig, axes = plt.subplots(3, 2, figsize=(11, 7), sharex="col", sharey="row")
    for col, (title, frames) in enumerate(
        (("real: Cork (offsets)", real_raw[real_pick]),
         ("simulated: paper box, |x - rest|", sim_raw[sim_pick][0]))
    ):
        n = frames.shape[0]
        t_pac = np.arange(n * 22) / PAC_RATE_HZ
        t = np.arange(n) / 100.0
        axes[0, col].plot(t_pac, frames[:, PAC].ravel(), lw=0.4)
        axes[0, col].set_title(title)
        axes[1, col].plot(t, frames[:, ELECTRODES], lw=0.6)
        axes[2, col].plot(t, frames[:, PDC], lw=0.8)
        axes[2, col].set_xlabel("time in trial (s)")
    axes[0, 0].set_ylabel("PAC (counts)")
    axes[1, 0].set_ylabel("electrodes (counts)")
    axes[2, 0].set_ylabel("PDC (counts)")
    fig.tight_layout()
    paths.append(out_dir / "simulator_raw_traces.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)

    # 2. PAC spectra: median PSD over trials, real vs simulated (flat objects and all)
    fig, ax = plt.subplots(figsize=(8, 5))
    groups = (
        ("real, 20 flat materials", [s.psd for s in real], "k"),
        ("sim, flat objects, |x - rest|", [s.psd for s in sim if s.label in sim_flat_labels], "C0"),
        ("sim, all 22 objects, |x - rest|", [s.psd for s in sim], "C1"),
    )
    for label, psds, colour in groups:
        arr = np.array(psds)
        ax.loglog(freqs[1:], np.median(arr, axis=0)[1:], color=colour, label=label)
        ax.fill_between(freqs[1:], *np.percentile(arr, [25, 75], axis=0)[:, 1:],
                        color=colour, alpha=0.15)
    for edge in (10.0, 1040.0):
        ax.axvline(edge, color="grey", ls=":", lw=0.8)
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("PAC power spectral density (counts²/Hz)")
    ax.set_title("PAC spectra (median and inter-quartile range over trials)")
    ax.legend()
    fig.tight_layout()
    paths.append(out_dir / "simulator_pac_spectra.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)

    # 3. contact deltas: per-electrode median offset and PDC offset distributions
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    idx = np.arange(1, 20)
    for label, stats, colour in (("real", real, "k"), ("sim", sim, "C0")):
        ele = np.array([s.electrode_delta for s in stats])
        axes[0].plot(idx, np.median(ele, axis=0), "o-", color=colour, label=label)
        axes[0].fill_between(idx, *np.percentile(ele, [25, 75], axis=0), color=colour,
                             alpha=0.15)
    axes[0].set_xlabel("electrode")
    axes[0].set_ylabel("median |delta| in trial (counts)")
    axes[0].set_yscale("symlog", linthresh=10)
    axes[0].legend()
    bins = np.linspace(0, 400, 41)
    axes[1].hist([s.pdc_delta for s in real], bins=bins, alpha=0.6, color="k", label="real",
                 density=True)
    axes[1].hist([s.pdc_delta for s in sim], bins=bins, alpha=0.6, color="C0", label="sim",
                 density=True)
    axes[1].set_xlabel("PDC contact delta (counts)")
    axes[1].legend()
    signed = np.array([np.median(raw[1][:, ELECTRODES], axis=0) for raw in sim_raw])
    axes[2].boxplot(signed, positions=idx, widths=0.6, showfliers=False)
    axes[2].axhline(0, color="grey", lw=0.8)
    axes[2].set_xlabel("electrode")
    axes[2].set_ylabel("sim signed delta (counts)")
    axes[2].set_title("sim: electrodes drop near the contact")
    fig.tight_layout()
    paths.append(out_dir / "simulator_contact_deltas.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)

    # 4. trial-to-trial spread: per class mean +- std of log PAC power and mean frequency
    fig, axes = plt.subplots(1, 2, figsize=(12, 5), sharex=True, sharey=True)
    for ax, (title, stats) in zip(axes, (("real materials", real), ("simulated objects", sim)),
                                  strict=True):
        labels = sorted({s.label for s in stats})
        for k, lab in enumerate(labels):
            p = np.log10([s.pac_rms**2 for s in stats if s.label == lab])
            m = np.array([s.pac_mean_hz for s in stats if s.label == lab])
            tint = plt.get_cmap("tab20")(k % 20)
            ax.errorbar(p.mean(), m.mean(), xerr=p.std(), yerr=m.std(), fmt="o", color=tint,
                        ms=4, capsize=2)
            ax.annotate(lab, (p.mean(), m.mean()), fontsize=6)
        ax.set_title(f"{title}: mean ± std over trials")
        ax.set_xlabel("log10 PAC power of offsets (counts²)")
        ax.set_yscale("log")
    axes[0].set_ylabel("PAC mean frequency (Hz)")
    fig.tight_layout()
    paths.append(out_dir / "simulator_spread.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    return paths


def main(argv: Sequence[str] | None = None) -> int:
    """Compute the comparison, print it as a markdown table and write the figures."""
    parser = argparse.ArgumentParser(
        prog="python -m experiments.compare_real", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--data", type=Path, default=DEFAULT_DATA, help="real dataset folder")
    parser.add_argument("--out", type=Path, default=Path("docs/figures"), help="figure folder")
    parser.add_argument("--per-object", type=int, default=20, help="simulated trials per object")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    if args.per_object < 2:
        parser.error("--per-object must be at least 2")
    try:
        real, real_raw, _ = real_trials(args.data)
    except (FileNotFoundError, RecordingError) as exc:
        print(f"compare_real: {exc}", file=sys.stderr)
        return 2
    library = shipped_library()
    sim, sim_raw = simulated_trials(library, library.names(), args.per_object, args.seed)
    flat = {n for n in library.names() if library[n].geometry.shape == "flat"}
    freqs, _ = signal.welch(np.zeros(4 * WELCH_SEGMENT), fs=PAC_RATE_HZ, nperseg=WELCH_SEGMENT)
    rows = summary(real, sim)
    flat_rows = summary(real, [s for s in sim if s.label in flat])
    print("| quantity | real (1000 trials) | sim, all 22 objects | sim, flat objects |")
    print("|---|---|---|---|")
    for (name, r, s), (_, _, sf) in zip(rows, flat_rows, strict=True):
        print(f"| {name} | {r} | {s} | {sf} |")
    paths = make_figures(args.out, freqs, real, real_raw, sim, sim_raw, flat)
    for p in paths:
        print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
