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
        n = self.values.shape[0]
        if self.values.ndim != 2 or self.values.shape[1] != len(self.names):
            raise SourceFormatError(
                f"descriptor table: values {self.values.shape} do not match {len(self.names)} names"
            )
        if len(self.blocks) != len(self.names):
            raise SourceFormatError("descriptor table: blocks and names differ in length")
        for field in ("labels", "fingers", "sources"):
            if len(getattr(self, field)) != n:
                raise SourceFormatError(f"descriptor table: {field} must have {n} entries")
        for field in ("trial_ids", "missing_fraction"):
            if getattr(self, field).shape != (n,):
                raise SourceFormatError(f"descriptor table: {field} must have shape ({n},)")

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

        names = strs("names")
        values = numbers("values", "fiu", "numbers")
        if values.ndim != 2 or values.shape[1] != len(names):
            raise SourceFormatError(
                f"{path}: values is {_describe(values)} but there are {len(names)} names; "
                f"expected a matrix (trials, {len(names)}), one column per name"
            )
        n = values.shape[0]
        out = np.asarray(values, dtype=np.float64)
        bad = int(np.count_nonzero(~np.isfinite(out)))
        if bad:
            raise SourceFormatError(f"{path}: values holds {bad} NaN or infinite entries")
        trial_ids = numbers("trial_ids", "iu", "integers")
        missing_fraction = numbers("missing_fraction", "fiu", "numbers")
        rows = {"labels": strs("labels"), "fingers": strs("fingers"), "sources": strs("sources")}
        for key, arr in (("trial_ids", trial_ids), ("missing_fraction", missing_fraction)):
            if arr.shape != (n,):
                raise SourceFormatError(
                    f"{path}: {key} is {_describe(arr)}; expected one entry per trial ({n})")
        for key, items in rows.items():
            if len(items) != n:
                raise SourceFormatError(
                    f"{path}: {key} has {len(items)} entries; expected one per trial ({n})")
        blocks = strs("blocks")
        if len(blocks) != len(names):
            raise SourceFormatError(
                f"{path}: blocks has {len(blocks)} entries; expected one per name ({len(names)})")
        return cls(
            values=out,
            names=names,
            blocks=blocks,
            labels=rows["labels"],
            trial_ids=np.asarray(trial_ids, dtype=np.int64),
            fingers=rows["fingers"],
            missing_fraction=np.asarray(missing_fraction, dtype=np.float64),
            sources=rows["sources"],
        )


def _describe(arr: npt.NDArray[np.generic]) -> str:
    """How a message shows an array: its dtype and shape."""
    return f"a {arr.dtype} array of shape {arr.shape}"
