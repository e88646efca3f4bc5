"""Descriptor tables: many trials' descriptors with names and labels, saved as plain npz.

The file loads with ``numpy.load(path, allow_pickle=False)``: numeric arrays
plus unicode string arrays, no objects.
"""

from __future__ import annotations

import io
import zipfile
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Final

import numpy as np
import numpy.typing as npt

from texture_features.atomic_io import atomic_write
from texture_features.descriptors import (
    DEFAULT_CONFIG,
    DescriptorConfig,
    DescriptorExtractor,
)
from texture_features.errors import SourceFormatError
from texture_features.trial import TrialWindow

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
    def load(cls, path: str | Path) -> DescriptorTable:
        """Read a table written by save (allow_pickle=False)."""
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as data:
                missing = [k for k in TABLE_KEYS if k not in data.files]
                if missing:
                    raise SourceFormatError(f"{path}: missing key(s) {', '.join(missing)}")
                a = {k: data[k] for k in TABLE_KEYS}
        except FileNotFoundError:
            raise SourceFormatError(f"{path}: no such file") from None
        except (OSError, zipfile.BadZipFile, ValueError) as exc:
            if isinstance(exc, SourceFormatError):
                raise
            raise SourceFormatError(f"{path}: not a descriptor table ({exc})") from None

        def strs(key: str) -> tuple[str, ...]:
            return tuple(str(s) for s in a[key].reshape(-1))

        return cls(
            values=np.asarray(a["values"], dtype=np.float64).reshape(-1, a["names"].size),
            names=strs("names"),
            blocks=strs("blocks"),
            labels=strs("labels"),
            trial_ids=np.asarray(a["trial_ids"], dtype=np.int64),
            fingers=strs("fingers"),
            missing_fraction=np.asarray(a["missing_fraction"], dtype=np.float64),
            sources=strs("sources"),
        )
