"""Reader for the real BioTac_slide_20_50 dataset npz (20 materials x 50 trials).

The file is read in place (never copied into the project); each trial becomes
a one-finger TrialWindow so it flows through the same descriptor core as the
simulated and recorded trials.
"""

from __future__ import annotations

import os
import zipfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Final

import numpy as np
import numpy.typing as npt
from tactile_common.layout import COLUMNS, N_COLUMNS, finger_index

from texture_features.errors import SourceFormatError
from texture_features.trial import TrialWindow

DATASET_ENV: Final[str] = "BIOTAC_SLIDE_20_50"
"""Environment variable that may point at the dataset npz (or its directory)."""

DATASET_FILE: Final[str] = "biotac_slide_20_50.npz"
_REL_PATH: Final[Path] = Path("shared") / "datasets" / "biotac_slide_20_50" / DATASET_FILE
_KEYS: Final[tuple[str, ...]] = (
    "frames",
    "timestamp",
    "offsets",
    "material",
    "trial",
    "columns",
    "material_names",
)


def default_dataset_path() -> Path | None:
    """Where the real dataset is, or None.

    $BIOTAC_SLIDE_20_50 (file or directory) wins; otherwise the first ancestor
    directory whose sibling ``shared/datasets/biotac_slide_20_50`` holds the npz.
    """
    env = os.environ.get(DATASET_ENV)
    if env:
        p = Path(env)
        p = p / DATASET_FILE if p.is_dir() else p
        return p if p.is_file() else None
    for parent in Path(__file__).resolve().parents:
        candidate = parent.parent / _REL_PATH
        if candidate.is_file():
            return candidate
    return None


@dataclass(frozen=True, eq=False)
class RealDataset:
    """The dataset arrays, validated; ``window(i)`` gives trial i as a TrialWindow."""

    path: Path
    frames: npt.NDArray[np.int16]
    timestamp: npt.NDArray[np.float64]
    offsets: npt.NDArray[np.int64]
    material: npt.NDArray[np.int64]
    trial: npt.NDArray[np.int64]
    material_names: tuple[str, ...]
    finger: str = "ff"

    @classmethod
    def load(cls, path: str | Path, finger: str = "ff") -> RealDataset:
        """Load and validate the npz (allow_pickle=False); errors name the file and key."""
        path = Path(path)
        finger_index(finger)
        try:
            with np.load(path, allow_pickle=False) as data:
                missing = [k for k in _KEYS if k not in data.files]
                if missing:
                    raise SourceFormatError(f"{path}: missing key(s) {', '.join(missing)}")
                arrays = {k: data[k] for k in _KEYS}
        except FileNotFoundError:
            raise SourceFormatError(f"{path}: no such file") from None
        except (OSError, zipfile.BadZipFile, ValueError) as exc:
            if isinstance(exc, SourceFormatError):
                raise
            raise SourceFormatError(f"{path}: not a readable npz dataset ({exc})") from None
        return cls._validated(path, arrays, finger)

    @classmethod
    def _validated(
        cls, path: Path, a: dict[str, npt.NDArray[np.generic]], finger: str
    ) -> RealDataset:
        columns = tuple(str(c) for c in a["columns"].reshape(-1))
        if columns != COLUMNS:
            raise SourceFormatError(
                f"{path}: unknown column layout {columns[:5]}...; expected {', '.join(COLUMNS)}"
            )
        frames = a["frames"]
        if frames.ndim != 2 or frames.shape[1] != N_COLUMNS:
            raise SourceFormatError(f"{path}: frames must be (N, {N_COLUMNS}), got {frames.shape}")
        n = frames.shape[0]
        timestamp = np.asarray(a["timestamp"], dtype=np.float64)
        if timestamp.shape != (n,):
            raise SourceFormatError(f"{path}: timestamp must be ({n},), got {timestamp.shape}")
        offsets = np.asarray(a["offsets"]).astype(np.int64)
        if offsets.ndim != 1 or offsets.size < 2:
            raise SourceFormatError(f"{path}: offsets must be 1-D with at least 2 entries")
        if offsets[0] != 0 or offsets[-1] != n or np.any(np.diff(offsets) < 0):
            raise SourceFormatError(f"{path}: offsets must rise from 0 to {n} (number of frames)")
        n_trials = offsets.size - 1
        material = np.asarray(a["material"]).astype(np.int64)
        trial = np.asarray(a["trial"]).astype(np.int64)
        if material.shape != (n_trials,) or trial.shape != (n_trials,):
            raise SourceFormatError(
                f"{path}: material and trial must have {n_trials} entries (one per trial)"
            )
        names = tuple(str(m) for m in a["material_names"].reshape(-1))
        bad = np.flatnonzero((material < 1) | (material > len(names)))
        if bad.size:
            raise SourceFormatError(
                f"{path}: trial {int(bad[0])} has material {int(material[bad[0]])}, "
                f"outside 1..{len(names)}"
            )
        if not np.isfinite(frames).all():
            raise SourceFormatError(f"{path}: frames hold NaN or infinite values")
        return cls(
            path, frames.astype(np.int16), timestamp, offsets, material, trial, names, finger
        )

    @property
    def n_trials(self) -> int:
        """Number of trials."""
        return int(self.offsets.size - 1)

    @property
    def labels(self) -> tuple[str, ...]:
        """Material name of every trial."""
        return tuple(self.material_names[m - 1] for m in self.material)

    def window(self, i: int) -> TrialWindow:
        """Trial i as a one-finger TrialWindow; an empty trial raises naming it."""
        if not 0 <= i < self.n_trials:
            raise IndexError(f"{self.path}: trial index {i} outside 0..{self.n_trials - 1}")
        lo, hi = int(self.offsets[i]), int(self.offsets[i + 1])
        if hi <= lo:
            raise SourceFormatError(
                f"{self.path}: trial {i} (material {int(self.material[i])}, "
                f"trial {int(self.trial[i])}) has no frames"
            )
        frames = self.frames[lo:hi].astype(np.float64)[:, None, :]
        stamps = np.round(self.timestamp[lo:hi] * 1e9).astype(np.int64)
        return TrialWindow(
            window=frames,
            trial_id=i,
            label=self.material_names[int(self.material[i]) - 1],
            fingers=(self.finger,),
            source=str(self.path),
            stamps_ns=stamps,
        )

    def __iter__(self) -> Iterator[TrialWindow]:
        return (self.window(i) for i in range(self.n_trials))

    def __len__(self) -> int:
        return self.n_trials
