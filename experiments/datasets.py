"""Descriptor datasets for the experiments: simulated trials and the real BioTac recordings.

Both come out as a :class:`DescriptorSet` (one descriptor row per trial, its label, the
descriptor names). Descriptors are computed by the feature library
(``texture_features``) exactly as the feature node does; they are memoised in memory
for the life of the process, and the real dataset's matrix may also be cached in a
file keyed by a hash of the descriptor configuration and code, so a run works (only
slower) without the cache.
"""

from __future__ import annotations

import hashlib
import inspect
import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from biotac_driver_sim.objects import ObjectLibrary, shipped_library
from biotac_driver_sim.synthesis import generate_trial
from numpy.typing import NDArray
from tactile_common.layout import finger_index
from texture_features.dataset import RealDataset, default_dataset_path
from texture_features.descriptors import DEFAULT_CONFIG, DescriptorConfig, descriptor_names
from texture_features.trial import TrialWindow

from biotac_driver_sim.config import SynthesisConfig
from experiments.errors import DatasetMissingError, ProtocolError
from texture_features import blocks, descriptor_config, descriptors, signals

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


@dataclass(frozen=True, eq=False)
class DescriptorSet:
    """Descriptors ``X`` (n, d) of n trials with their labels and the descriptor names."""

    X: FloatArray
    labels: tuple[str, ...]
    names: tuple[str, ...]
    source: str

    def __post_init__(self) -> None:
        if self.X.ndim != 2 or self.X.shape[0] != len(self.labels):
            raise ProtocolError(
                f"descriptor matrix {self.X.shape} does not match {len(self.labels)} labels"
            )
        if self.X.shape[1] != len(self.names):
            raise ProtocolError(
                f"descriptor matrix has {self.X.shape[1]} columns, {len(self.names)} names"
            )
        if not np.all(np.isfinite(self.X)):
            raise ProtocolError(f"{self.source}: descriptors contain NaN or infinity")

    @property
    def classes(self) -> tuple[str, ...]:
        """Distinct labels in order of first appearance."""
        return tuple(dict.fromkeys(self.labels))

    def indices(self, label: str) -> IntArray:
        """Row indices of one label, in file order."""
        idx = np.flatnonzero(np.asarray(self.labels) == label).astype(np.int64)
        if idx.size == 0:
            raise ProtocolError(f"{self.source}: no trials labelled {label!r}")
        return idx

    def count(self, label: str) -> int:
        """Number of trials of one label."""
        return int(np.sum(np.asarray(self.labels) == label))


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


_SIM_CACHE: dict[tuple[str, int, int, DescriptorConfig], FloatArray] = {}
_REAL_CACHE: dict[tuple[str, int | None, DescriptorConfig], DescriptorSet] = {}


def simulated_set(
    objects: Sequence[str],
    n_per_object: int,
    seed: int,
    config: DescriptorConfig = DEFAULT_CONFIG,
) -> DescriptorSet:
    """Simulated descriptors of the shipped objects, memoised per object in this process.

    Equal to :func:`simulated_descriptors` with the shipped library and the default
    synthesis configuration (the rows of one object do not depend on the others).
    """
    if n_per_object < 1:
        raise ProtocolError(f"n_per_object must be >= 1, got {n_per_object}")
    blocks: list[FloatArray] = []
    labels: list[str] = []
    for name in objects:
        key = (name, int(n_per_object), int(seed), config)
        if key not in _SIM_CACHE:
            X, _, _ = simulated_descriptors([name], n_per_object, seed, config)
            _SIM_CACHE[key] = X
        blocks.append(_SIM_CACHE[key])
        labels.extend([name] * n_per_object)
    return DescriptorSet(np.vstack(blocks), tuple(labels), descriptor_names(config), "simulator")


def real_dataset_path() -> Path:
    """The real dataset npz, or DatasetMissingError saying where it was looked for."""
    path = default_dataset_path()
    if path is None:
        raise DatasetMissingError(
            "real dataset biotac_slide_20_50.npz not found (set $BIOTAC_SLIDE_20_50 or place it "
            "under ../shared/datasets/biotac_slide_20_50/)"
        )
    return path


def _cache_key(path: Path, config: DescriptorConfig, max_per_label: int | None) -> str:
    """Hash of what the real descriptors depend on: data file, subset, config and code."""
    st = path.stat()
    h = hashlib.sha256()
    h.update(repr((config, max_per_label)).encode())
    h.update(f"{path.resolve()}:{st.st_size}:{st.st_mtime_ns}".encode())
    for module in (descriptors, descriptor_config, blocks, signals):  # the descriptor's code
        h.update(inspect.getsource(module).encode())
    return h.hexdigest()[:20]


def _load_cached(file: Path, n_dim: int) -> DescriptorSet | None:
    try:
        with np.load(file, allow_pickle=False) as data:
            X = np.asarray(data["X"], dtype=np.float64)
            labels = tuple(str(v) for v in data["labels"])
            names = tuple(str(v) for v in data["names"])
        if X.ndim != 2 or X.shape[1] != n_dim:
            return None
        return DescriptorSet(X, labels, names, str(file))
    except (OSError, KeyError, ValueError):
        return None


def real_set(
    config: DescriptorConfig = DEFAULT_CONFIG,
    path: Path | None = None,
    max_per_label: int | None = None,
    cache_dir: Path | None = None,
) -> DescriptorSet:
    """Descriptors of the real dataset's trials (the first ``max_per_label`` per material).

    ``cache_dir`` keeps the matrix in ``real_<hash>.npz`` there; a missing, stale or
    unreadable cache file is simply recomputed.
    """
    src = path if path is not None else real_dataset_path()
    if not src.is_file():
        raise DatasetMissingError(f"real dataset not found at {src}")
    if max_per_label is not None and max_per_label < 1:
        raise ProtocolError(f"max_per_label must be None or >= 1, got {max_per_label}")
    mem_key = (str(src.resolve()), max_per_label, config)
    names = descriptor_names(config)
    cache_file: Path | None = None
    if cache_dir is not None:
        cache_file = cache_dir / f"real_{_cache_key(src, config, max_per_label)}.npz"
    if mem_key in _REAL_CACHE:
        out = _REAL_CACHE[mem_key]
        if cache_file is not None and not cache_file.is_file():
            _save_cached(cache_file, out)
        return out
    if cache_file is not None and cache_file.is_file():
        hit = _load_cached(cache_file, len(names))
        if hit is not None:
            _REAL_CACHE[mem_key] = hit
            return hit
    data = RealDataset.load(src)
    all_labels = data.labels
    chosen: list[int] = []
    seen: dict[str, int] = {}
    for i, lab in enumerate(all_labels):
        if max_per_label is None or seen.get(lab, 0) < max_per_label:
            chosen.append(i)
            seen[lab] = seen.get(lab, 0) + 1
    X = np.vstack([data.window(i).descriptor(config) for i in chosen])
    labels = tuple(all_labels[i] for i in chosen)
    out = DescriptorSet(X, labels, names, str(src))
    if cache_file is not None:
        _save_cached(cache_file, out)
    _REAL_CACHE[mem_key] = out
    return out


def _save_cached(file: Path, data: DescriptorSet) -> None:
    """Write the matrix atomically (no pickle: plain arrays of floats and strings)."""
    file.parent.mkdir(parents=True, exist_ok=True)
    tmp = file.with_name(file.stem + ".tmp.npz")
    np.savez(tmp, X=data.X, labels=np.asarray(data.labels, dtype=np.str_),
             names=np.asarray(data.names, dtype=np.str_))
    tmp.replace(file)
