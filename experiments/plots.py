"""Figures of the experiment results (PNG, drawn off-screen with matplotlib's Agg backend)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np

PAPER_MARKERS: dict[str, tuple[float, float]] = {"fig3a": (0.97, 1.00), "fig3b": (0.94, 1.00)}
"""The paper's hybrid accuracy (t = 1, t = 10) on its own robot data, for orientation."""


def _save(fig: Any, path: Path) -> Path:
    """Lay out, write and close a figure."""
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path


def curve_figure(result: Mapping[str, Any], path: Path, variants: Sequence[str] = ()) -> Path:
    """Accuracy against t: hybrid and no-transfer with ±1 std bands, variants as lines."""
    t = np.asarray(result["t"], dtype=np.float64)
    fig, ax = plt.subplots(figsize=(7.0, 4.6), dpi=110)
    for key, color, label in (("hybrid", "tab:blue", "hybrid (default)"),
                              ("no_transfer", "tab:red", "no transfer (PA)")):
        mean = np.asarray(result[key]["mean"])
        std = np.asarray(result[key]["std"])
        ax.plot(t, mean, "o-", color=color, lw=2.2, label=label, zorder=3)
        ax.fill_between(t, np.clip(mean - std, 0, 1), np.clip(mean + std, 0, 1),
                        color=color, alpha=0.15, lw=0)
    styles = ["--", ":", "-.", (0, (5, 1)), (0, (3, 1, 1, 1)), (0, (1, 1))]
    colors = ["tab:green", "tab:orange", "tab:purple", "tab:brown", "tab:olive", "tab:cyan",
              "tab:gray", "tab:pink"]
    for i, name in enumerate(variants):
        v = result.get("variants", {}).get(name)
        if v is None:
            continue
        ax.plot(t, v["mean"], linestyle=styles[i % len(styles)], color=colors[i % len(colors)],
                lw=1.4, label=name)
    paper = PAPER_MARKERS.get(str(result["name"]))
    if paper is not None and t.size:
        ax.plot([t[0], t[-1]], list(paper), "k*", ms=11, label="paper (its robot data)")
    proto = result.get("protocol", {})
    ax.set_title(
        f"{result['name']}: {proto.get('dataset', '')}, K = {proto.get('n_priors', '?')} priors, "
        f"M = {proto.get('n_new', '?')} new, {proto.get('reps', '?')} reps, "
        f"priors {result['prior_accuracy']:.3f}", fontsize=9)
    ax.set_xlabel("t (training trials per new texture)")
    ax.set_ylabel("accuracy on the new test trials")
    ax.set_xticks(t)
    lo = min(float(np.min(result["hybrid"]["mean"])), float(np.min(result["no_transfer"]["mean"])))
    ax.set_ylim(max(0.0, min(0.5, lo - 0.05)), 1.005)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower right", ncol=2)
    return _save(fig, path)


def confusion_figure(result: Mapping[str, Any], path: Path) -> Path:
    """The clustering confusion matrix (first repetition) with the dissimilar set marked."""
    labels = list(result["labels"])
    conf = np.asarray(result["confusion"], dtype=np.float64)
    priors = set(result.get("priors", []))
    dissimilar = set(result["dissimilar"])
    fig, ax = plt.subplots(figsize=(9.0, 8.0), dpi=110)
    ax.imshow(conf, cmap="Blues")
    n = len(labels)
    for i in range(n):
        for j in range(n):
            if conf[i, j]:
                ax.text(j, i, f"{int(conf[i, j])}", ha="center", va="center", fontsize=6,
                        color="white" if conf[i, j] > 0.6 * conf.max() else "black")
    names = [f"*{lab}*" if lab in dissimilar else lab for lab in labels]
    ax.set_xticks(range(n), names, rotation=90, fontsize=7)
    ax.set_yticks(range(n), names, fontsize=7)
    n_prior = sum(1 for lab in labels if lab in priors)
    if 0 < n_prior < n:
        ax.axhline(n_prior - 0.5, color="k", lw=0.8)
        ax.axvline(n_prior - 0.5, color="k", lw=0.8)
    ax.set_xlabel("identified as (cluster mapped by Hungarian assignment)")
    ax.set_ylabel("actual object")
    ax.set_title(f"{result['name']}: EM clustering, held-out trials; *dissimilar* = "
                 f"{', '.join(result['dissimilar'])}", fontsize=8)
    return _save(fig, path)


def live_offline_figure(result: Mapping[str, Any], path: Path) -> Path:
    """real-live: per trial the live descriptor's largest difference from the offline one
    (exact zeros drawn at the axis floor, missing trials as red marks on top), and the live
    and offline learning curves."""
    per_trial = result["descriptor_diff_per_trial"]
    ids = np.asarray([int(k) for k in per_trial])
    diffs = np.asarray([np.nan if v is None else v for v in per_trial.values()], dtype=float)
    floor, top, tol = 1e-18, 1e-3, 1e-9
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11.0, 4.2), dpi=110)
    ok = ~np.isnan(diffs) & (diffs <= tol)
    ax.semilogy(ids[ok], np.maximum(diffs[ok], floor), ".", ms=3, color="tab:blue",
                label="live vs offline, max |difference|")
    off = ~np.isnan(diffs) & ~ok
    if off.any():
        ax.plot(ids[off], np.minimum(diffs[off], top), "x", color="tab:red", ms=6,
                label=f"above the tolerance ({int(off.sum())}; drawn at most {top:g})")
    lost = ids[np.isnan(diffs)]
    if lost.size:
        ax.plot(lost, np.full(lost.size, top), "|", color="tab:red", ms=10,
                label=f"no live descriptor ({lost.size})")
    ax.axhline(tol, color="k", ls="--", lw=1, label=f"tolerance {tol:g}")
    ax.set_ylim(floor / 2, 2 * top)
    ax.set_xlabel("trial (npz index)")
    ax.set_ylabel(f"max |live - offline| (0 drawn at {floor:g})")
    ax.set_title(f"{result['trials_complete']}/{result['trials_total']} trials equal; "
                 f"largest difference {result['descriptor_max_abs_diff']}", fontsize=9)
    ax.legend(fontsize=7, loc="upper right")
    t = np.asarray(result["t"])
    for key, color in (("hybrid", "tab:blue"), ("no_transfer", "tab:red")):
        bx.plot(t, result[key]["mean"], "o-", color=color, lw=2, label=f"{key}, live")
        bx.plot(t, result[f"offline_{key}"]["mean"], "x--", color="k", ms=7, lw=1,
                label=f"{key}, offline")
    bx.set_xlabel("t (training trials per new texture)")
    bx.set_ylabel("accuracy on the new test trials")
    bx.set_xticks(t)
    bx.grid(alpha=0.3)
    bx.set_title(f"{result['protocol']['reps']} reps; service repetition matches the "
                 f"library: {result['service_repetition_matches_library']}", fontsize=9)
    bx.legend(fontsize=7, loc="lower right")
    return _save(fig, path)
