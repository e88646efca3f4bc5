"""Descriptor datasets for the experiments: simulated trials and the real BioTac recordings."""

from __future__ import annotations

import zlib
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from biotac_driver_sim.layout import finger_index
from biotac_driver_sim.objects import ObjectLibrary, shipped_library
from biotac_driver_sim.synthesis import generate_trial
from numpy.typing import NDArray
from texture_features.descriptors import DEFAULT_CONFIG, DescriptorConfig, descriptor_names
from texture_features.trial import TrialWindow

from biotac_driver_sim.config import SynthesisConfig

REAL_DATASET = (
    Path(__file__).resolve().parents[2] / "shared" / "datasets" / "biotac_slide_20_50"
    / "biotac_slide_20_50.npz"
)


def simulated_descriptors(
    objects: Sequence[str],
    n_per_object: int,
    seed: int,
    config: DescriptorConfig = DEFAULT_CONFIG,
    synthesis: SynthesisConfig | None = None,
    library: ObjectLibrary | None = None,
) -> tuple[NDArray[np.float64], list[str], tuple[str, ...]]:
    """(X, labels, names): ``n_per_object`` simulated explorations of each object.

    Each object's trials use their own generator derived from (seed, object name), so a
    subset of objects gets the same trials as in the full set.
    """
    lib = library or shipped_library()
    syn = synthesis or SynthesisConfig()
    rows: list[NDArray[np.float64]] = []
    labels: list[str] = []
    for name in objects:
        rng = np.random.default_rng(np.random.SeedSequence([seed, zlib.crc32(name.encode()), 7]))
        spec = lib[name]
        for i in range(n_per_object):
            trial = generate_trial(spec, rng, syn)
            idx = [finger_index(f) for f in trial.sliding_fingers]
            window = TrialWindow(trial.frames[:, idx, :].astype(np.float64), i, name,
                                 trial.sliding_fingers, source="simulator")
            rows.append(window.descriptor(config))
            labels.append(name)
    return np.vstack(rows), labels, descriptor_names(config)
