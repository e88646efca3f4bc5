"""Descriptor tables: many trials' descriptors with names and labels, saved as plain npz.

The file loads with ``numpy.load(path, allow_pickle=False)``: numeric arrays
plus unicode string arrays, no objects.
"""

from __future__ import annotations

import io
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Final

import numpy as np
import numpy.typing as npt
from tactile_common.atomic_io import atomic_write
from tactile_common.safe_read import FileRefusedError, load_npz_file

from texture_features.descriptors import (
    DEFAULT_CONFIG,
    DescriptorConfig,
    DescriptorExtractor,
)
from texture_features.errors import SourceFormatError
from texture_features.trial import TrialWindow

MAX_TABLE_BYTES: Final[int] = 256 * 1024 * 1024
"""Largest descriptor table read, on disk and inflated: 200,000 trials (the learner's
prior-sample limit) of 30 values with their labels and bag paths take about 100 MB."""

TABLE_KEYS: Final[tuple[str, ...]] = (
    "values",
    "names",
    "blocks",
    "labels",
    "trial_ids",
    "fingers",
    "missing_fraction",
    "sources",
)


def _strings(items: Sequence[str]) -> npt.NDArray[np.str_]:
    return np.asarray(list(items), dtype=np.str_).reshape(len(items))


@dataclass(frozen=True, eq=False)
class DescriptorTable:
    """One row per trial: ``values`` (n, d), and per-row label, trial id, fingers, source.

    ``fingers`` holds each row's sliding fingers joined by commas.
    """

    values: npt.NDArray[np.float64]
    names: tuple[str, ...]
    blocks: tuple[str, ...]
    labels: tuple[str, ...]
    trial_ids: npt.NDArray[np.int64]
    fingers: tuple[str, ...]
    missing_fraction: npt.NDArray[np.float64]
    sources: tuple[str, ...]

    def __post_init__(self) -> None:
        """Every row has its label, id, fingers and source; every column its name and block."""
        names = len(self.names)
        if self.values.ndim != 2 or self.values.shape[1] != names:
            raise SourceFormatError(
                f"values is {_describe(self.values)} but there are {names} names; "
                f"expected a matrix (trials, {names}), one column per name"
            )
        n = self.values.shape[0]
        for field in ("trial_ids", "missing_fraction"):
            arr = getattr(self, field)
            if arr.shape != (n,):
                raise SourceFormatError(
                    f"{field} is {_describe(arr)}; expected one entry per trial ({n})")
        for field in ("labels", "fingers", "sources"):
            if len(getattr(self, field)) != n:
                raise SourceFormatError(f"{field} has {len(getattr(self, field))} entries; "
                                        f"expected one per trial ({n})")
        if len(self.blocks) != names:
            raise SourceFormatError(
                f"blocks has {len(self.blocks)} entries; expected one per name ({names})")

    def __len__(self) -> int:
        return int(self.values.shape[0])

    @classmethod
    def from_trials(
        cls, trials: Iterable[TrialWindow], config: DescriptorConfig = DEFAULT_CONFIG
    ) -> DescriptorTable:
        """Descriptors of the trials; a bad trial raises naming its source and id."""
        extractor = DescriptorExtractor(config)
        rows: list[npt.NDArray[np.float64]] = []
        labels: list[str] = []
        ids: list[int] = []
        fingers: list[str] = []
        missing: list[float] = []
        sources: list[str] = []
        for trial in trials:
            rows.append(trial.descriptor(config))
            labels.append(trial.label)
            ids.append(trial.trial_id)
            fingers.append(",".join(trial.fingers))
            missing.append(trial.missing_fraction)
            sources.append(trial.source)
        values = np.vstack(rows) if rows else np.zeros((0, extractor.dim))
        return cls(
            values=values,
            names=extractor.names,
            blocks=extractor.blocks,
            labels=tuple(labels),
            trial_ids=np.asarray(ids, dtype=np.int64),
            fingers=tuple(fingers),
            missing_fraction=np.asarray(missing, dtype=np.float64),
            sources=tuple(sources),
        )

    @classmethod
    def from_rows(
        cls,
        values: npt.ArrayLike,
        names: Sequence[str],
        labels: Sequence[str],
        source: str,
        fingers: str = "ff,mf",
        blocks: Sequence[str] | None = None,
        trial_ids: npt.ArrayLike | None = None,
    ) -> DescriptorTable:
        """Labelled descriptors computed elsewhere, one row per whole trial from one source:
        the table a caller of ``train_priors`` writes from its own arrays. ``blocks`` None
        gives each name its own block; ``trial_ids`` None numbers the rows from 0."""
        X = np.asarray(values, dtype=np.float64)
        n = X.shape[0] if X.ndim else 0
        return cls(
            values=X,
            names=tuple(names),
            blocks=tuple(names if blocks is None else blocks),
            labels=tuple(labels),
            trial_ids=np.arange(n, dtype=np.int64) if trial_ids is None
            else np.asarray(trial_ids, dtype=np.int64),
            fingers=(fingers,) * n,
            missing_fraction=np.zeros(n),
            sources=(source,) * n,
        )

    def save(self, path: str | Path) -> Path:
        """Write the table atomically as an uncompressed npz of plain arrays; returns the file.

        numpy appends ``.npz`` to a name without it; the returned path says so.
        """
        out = Path(path)
        if out.suffix != ".npz":
            out = out.with_name(out.name + ".npz")
        buf = io.BytesIO()
        np.savez(
            buf,
            values=np.asarray(self.values, dtype=np.float64),
            names=_strings(self.names),
            blocks=_strings(self.blocks),
            labels=_strings(self.labels),
            trial_ids=np.asarray(self.trial_ids, dtype=np.int64),
            fingers=_strings(self.fingers),
            missing_fraction=np.asarray(self.missing_fraction, dtype=np.float64),
            sources=_strings(self.sources),
        )
        atomic_write(out, buf.getvalue())
        return out

    @classmethod
    def load(
        cls,
        path: str | Path,
        max_bytes: int = MAX_TABLE_BYTES,
        max_uncompressed: int = MAX_TABLE_BYTES,
    ) -> DescriptorTable:
        """Read a table written by :meth:`save`; anything else is refused, never reshaped.

        Only a regular file of at most ``max_bytes`` is read (a FIFO, device or directory
        is refused at once, without blocking), an npz whose members inflate to more than
        ``max_uncompressed`` bytes is refused before inflating, and every array must have
        the kind and shape :meth:`save` writes: ``values`` (n, len(names)) of numbers,
        string vectors, ``trial_ids`` integers. Each refusal is a SourceFormatError
        naming the file and the problem.
        """
        path = Path(path)
        try:
            a = load_npz_file(path, max_bytes, max_uncompressed)
        except FileRefusedError as exc:
            raise SourceFormatError(f"{exc}; expected a descriptor table (.npz)") from None
        missing = [k for k in TABLE_KEYS if k not in a]
        if missing:
            raise SourceFormatError(
                f"{path} is not a descriptor table: missing array(s) {', '.join(missing)} "
                f"(a table holds {', '.join(TABLE_KEYS)})"
            )

        def strs(key: str) -> tuple[str, ...]:
            arr = a[key]
            if arr.dtype.kind != "U" or arr.ndim != 1:
                raise SourceFormatError(
                    f"{path}: {key} is {_describe(arr)}; expected a vector of strings")
            return tuple(str(s) for s in arr)

        def numbers(key: str, kinds: str, what: str) -> npt.NDArray[np.generic]:
            arr = a[key]
            if arr.dtype.kind not in kinds:
                raise SourceFormatError(f"{path}: {key} is {_describe(arr)}; expected {what}")
            return arr

        values = numbers("values", "fiu", "numbers")
        out = np.asarray(values, dtype=np.float64)
        bad = int(np.count_nonzero(~np.isfinite(out)))
        if bad:
            raise SourceFormatError(f"{path}: values holds {bad} NaN or infinite entries")
        names, blocks = strs("names"), strs("blocks")
        labels, fingers, sources = strs("labels"), strs("fingers"), strs("sources")
        trial_ids = np.asarray(numbers("trial_ids", "iu", "integers"), dtype=np.int64)
        missing_fraction = np.asarray(numbers("missing_fraction", "fiu", "numbers"),
                                      dtype=np.float64)
        try:
            return cls(values=out, names=names, blocks=blocks, labels=labels,
                       trial_ids=trial_ids, fingers=fingers, missing_fraction=missing_fraction,
                       sources=sources)
        except SourceFormatError as exc:
            raise SourceFormatError(f"{path}: {exc}") from None

def _describe(arr: npt.NDArray[np.generic]) -> str:
    """How a message shows an array: its dtype and shape."""
    return f"a {arr.dtype} array of shape {arr.shape}"
