"""The figures of the sim-vs-real run: traces, statistics and learning curves."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any, Final

import numpy as np
from numpy.typing import NDArray
from tactile_common.layout import ELECTRODES, PAC, PAC_RATE_HZ, PDC

from experiments.compare_real import TRIAL_STATISTICS, TrialStats
from experiments.sim_stats import (
    NAME,
    VIBRATION_STATISTICS,
    WITHIN_MATERIAL_STATISTICS,
    VibrationStats,
    defined_values,
    within_material_cv,
)

TRACE_MATERIAL: Final[str] = "Cork"
"""The material whose real and simulated traces the figure shows side by side."""


def _pyplot() -> Any:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise SystemExit(f"{NAME} needs matplotlib: {exc}") from exc
    return plt


def trace_figure(
    path: Path, real: Sequence[TrialStats], real_raw: Sequence[NDArray[np.float64]],
    sim: Sequence[TrialStats], sim_raw: Sequence[NDArray[np.float64]],
) -> Path:
    """One real and one simulated trial of the same held-out material on shared axes."""
    plt = _pyplot()
    r = next(i for i, s in enumerate(real) if s.label == TRACE_MATERIAL)
    s = next(i for i, t in enumerate(sim) if t.label == TRACE_MATERIAL)
    fig, axes = plt.subplots(3, 2, figsize=(11, 7), sharex=True, sharey="row")
    for col, (title, frames) in enumerate(
        ((f"real: {TRACE_MATERIAL} (offsets)", real_raw[r]),
         (f"simulated flat slide: {TRACE_MATERIAL}, |x - rest|", sim_raw[s]))
    ):
        n = frames.shape[0]
        axes[0, col].plot(np.arange(n * 22) / PAC_RATE_HZ, frames[:, PAC].ravel(), lw=0.4)
        axes[0, col].set_title(title)
        axes[1, col].plot(np.arange(n) / 100.0, frames[:, ELECTRODES], lw=0.6)
        axes[2, col].plot(np.arange(n) / 100.0, frames[:, PDC], lw=0.8)
        axes[2, col].set_xlabel("time in trial (s)")
    axes[0, 0].set_ylabel("PAC (counts)")
    axes[1, 0].set_ylabel("electrodes (counts)")
    axes[2, 0].set_ylabel("PDC (counts)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def statistics_figure(
    path: Path, real: Sequence[TrialStats], sim: Sequence[TrialStats],
    real_vib: Sequence[VibrationStats], sim_vib: Sequence[VibrationStats],
) -> Path:
    """Per statistic, the real and simulated distributions over the held-out trials (per
    material for the within-material spreads)."""
    plt = _pyplot()
    fig, axes = plt.subplots(4, 4, figsize=(15, 12))
    panels = [(name, [value(t) for t in real], [value(t) for t in sim])
              for name, value in TRIAL_STATISTICS]
    panels += [(name, defined_values(real_vib, key), defined_values(sim_vib, key))
               for name, key in VIBRATION_STATISTICS]
    panels += [(f"{name} (per material)", within_material_cv(real, key),
                within_material_cv(sim, key)) for name, key in WITHIN_MATERIAL_STATISTICS]
    for ax, (name, r, s) in zip(axes.ravel(), panels, strict=False):
        ax.boxplot([r, s], showfliers=False)
        ax.set_xticks([1, 2], ["real", "sim"])
        ax.set_title(name, fontsize=9)
    for ax in axes.ravel()[len(panels):]:
        ax.set_axis_off()
    fig.suptitle("held-out materials: real (box = IQR) and simulated flat slide")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path



def learning_figure(path: Path, learning: dict[str, Any]) -> Path:
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for k, name in enumerate(learning["curves"]["real"]):
        for label, style in (("real", "-"), ("sim", "--")):
            y = learning["curves"][label][name]
            ax.plot(np.arange(1, len(y) + 1), y, style, color=f"C{k}", label=f"{name}, {label}")
    ax.set_xlabel("training samples per new material (t)")
    ax.set_ylabel("accuracy on the 10 new materials")
    ax.set_title(f"real-data protocol, {learning['reps']} draws: real vs simulated materials")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
