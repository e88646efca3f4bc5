"""The one reader of each recorded-trial format: the real dataset's npz and its CSV layout.

What is read here is the recording as stored (counts, timestamps, labels), checked once as it
enters, with no descriptor code: ``texture_features`` builds its TrialWindows on these
readers and ``tactile_bags``' ``recording_to_bag`` writes them into bags. Every problem is
a :class:`RecordingError` naming the file (and the line or trial), because these files come
from outside the project.

- npz (``biotac_slide_20_50.npz``): ``frames`` (N, 44) counts, ``timestamp`` (N,) POSIX
  seconds, ``offsets`` (trials + 1,), ``material`` and ``trial`` (one per trial),
  ``columns`` and ``material_names``; loaded with ``allow_pickle=False``.
- CSV (``matX_N_bio.csv``, one trial a file): header ``timestamp,tdc,tac,pdc,pac1..pac22,
  ele1..ele19``, one line per frame, a trailing comma allowed.
"""

from __future__ import annotations

import math
import os
import re
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Final, Self

import numpy as np
import numpy.typing as npt

from tactile_common.layout import COLUMNS, N_COLUMNS


class RecordingError(ValueError):
    """A recording file does not have the expected layout; the message names file and place."""


DATASET_ENV: Final[str] = "BIOTAC_SLIDE_20_50"
"""Environment variable that may point at the dataset npz (or its directory)."""
DATASET_FILE: Final[str] = "biotac_slide_20_50.npz"
_REL_PATH: Final[Path] = Path("shared") / "datasets" / "biotac_slide_20_50" / DATASET_FILE
NPZ_KEYS: Final[tuple[str, ...]] = (
    "frames",
    "timestamp",
    "offsets",
    "material",
    "trial",
    "columns",
    "material_names",
)
CSV_HEADER: Final[tuple[str, ...]] = ("timestamp", *COLUMNS)
_N_FIELDS: Final[int] = len(CSV_HEADER)
_NAME_PATTERN: Final[re.Pattern[str]] = re.compile(r"^mat(\d+)_(\d+)_bio$")
_DECIMAL: Final[re.Pattern[str]] = re.compile(r"^(\d+)(?:\.(\d*))?$")
_INT16: Final = np.iinfo(np.int16)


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


# ------------------------------------------------------------------------------------ npz


@dataclass(frozen=True, eq=False)
class NpzRecording:
    """The dataset arrays, validated: trial i is rows ``offsets[i]:offsets[i + 1]``."""

    path: Path
    frames: npt.NDArray[np.int16]
    timestamp: npt.NDArray[np.float64]
    offsets: npt.NDArray[np.int64]
    material: npt.NDArray[np.int64]
    trial: npt.NDArray[np.int64]
    material_names: tuple[str, ...]

    @classmethod
    def load(cls, path: str | Path) -> Self:
        """Load and validate the npz (allow_pickle=False); errors name the file and key."""
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as data:
                missing = [k for k in NPZ_KEYS if k not in data.files]
                if missing:
                    raise RecordingError(f"{path}: missing key(s) {', '.join(missing)}")
                arrays = {k: data[k] for k in NPZ_KEYS}
        except FileNotFoundError:
            raise RecordingError(f"{path}: no such file") from None
        except (OSError, zipfile.BadZipFile, ValueError) as exc:
            if isinstance(exc, RecordingError):
                raise
            raise RecordingError(f"{path}: not a readable npz dataset ({exc})") from None
        return cls(path, *_validated_npz(path, arrays))

    @property
    def n_trials(self) -> int:
        """Number of trials."""
        return int(self.offsets.size - 1)

    @property
    def labels(self) -> tuple[str, ...]:
        """Material name of every trial."""
        return tuple(self.material_names[m - 1] for m in self.material)

    def describe(self, i: int) -> str:
        """Trial i for messages: its index, material and trial number."""
        return f"trial {i} (material {int(self.material[i])}, trial {int(self.trial[i])})"

    def trial_frames(self, i: int) -> tuple[npt.NDArray[np.int16], npt.NDArray[np.int64]]:
        """Trial i's (n, 44) int16 frames (a view) and its stamps in integer nanoseconds.

        An index outside the file raises IndexError, an empty trial RecordingError naming it.
        """
        if not 0 <= i < self.n_trials:
            raise IndexError(f"{self.path}: trial index {i} outside 0..{self.n_trials - 1}")
        lo, hi = int(self.offsets[i]), int(self.offsets[i + 1])
        if hi <= lo:
            raise RecordingError(f"{self.path}: {self.describe(i)} has no frames")
        stamps = np.round(self.timestamp[lo:hi] * 1e9).astype(np.int64)
        return self.frames[lo:hi], stamps


def _validated_npz(
    path: Path, a: dict[str, npt.NDArray[np.generic]]
) -> tuple[
    npt.NDArray[np.int16], npt.NDArray[np.float64], npt.NDArray[np.int64],
    npt.NDArray[np.int64], npt.NDArray[np.int64], tuple[str, ...],
]:
    columns = tuple(str(c) for c in a["columns"].reshape(-1))
    if columns != COLUMNS:
        raise RecordingError(
            f"{path}: unknown column layout {columns[:5]}...; expected {', '.join(COLUMNS)}"
        )
    frames = a["frames"]
    if frames.ndim != 2 or frames.shape[1] != N_COLUMNS:
        raise RecordingError(f"{path}: frames must be (N, {N_COLUMNS}), got {frames.shape}")
    n = frames.shape[0]
    timestamp = np.asarray(a["timestamp"], dtype=np.float64)
    if timestamp.shape != (n,):
        raise RecordingError(f"{path}: timestamp must be ({n},), got {timestamp.shape}")
    offsets = np.asarray(a["offsets"]).astype(np.int64)
    if offsets.ndim != 1 or offsets.size < 2:
        raise RecordingError(f"{path}: offsets must be 1-D with at least 2 entries")
    if offsets[0] != 0 or offsets[-1] != n or np.any(np.diff(offsets) < 0):
        raise RecordingError(f"{path}: offsets must rise from 0 to {n} (number of frames)")
    n_trials = offsets.size - 1
    material = np.asarray(a["material"]).astype(np.int64)
    trial = np.asarray(a["trial"]).astype(np.int64)
    if material.shape != (n_trials,) or trial.shape != (n_trials,):
        raise RecordingError(
            f"{path}: material and trial must have {n_trials} entries (one per trial)"
        )
    names = tuple(str(m) for m in a["material_names"].reshape(-1))
    bad = np.flatnonzero((material < 1) | (material > len(names)))
    if bad.size:
        raise RecordingError(
            f"{path}: trial {int(bad[0])} has material {int(material[bad[0]])}, "
            f"outside 1..{len(names)}"
        )
    if not np.isfinite(frames).all():
        raise RecordingError(f"{path}: frames hold NaN or infinite values")
    return frames.astype(np.int16), timestamp, offsets, material, trial, names


# ------------------------------------------------------------------------------------ CSV


@dataclass(frozen=True, eq=False)
class CsvRecording:
    """One CSV file as read: (n, 44) float64 values in COLUMNS order, exact stamps, and the
    1-based line number of every row (for later messages); label and trial number from a
    ``matX_N_bio.csv`` name (else the file stem and 0)."""

    path: Path
    values: npt.NDArray[np.float64]
    stamps_ns: npt.NDArray[np.int64]
    line_numbers: npt.NDArray[np.int64]
    label: str
    trial: int

    def int16_frames(self) -> npt.NDArray[np.int16]:
        """The values as int16 counts; a fraction or a value outside int16 raises, naming
        the line and column (a BioTac frame holds whole counts)."""
        whole = (self.values == np.round(self.values)) & (self.values >= _INT16.min) & (
            self.values <= _INT16.max)
        if not whole.all():
            row, col = (int(v[0]) for v in np.nonzero(~whole))
            raise RecordingError(
                f"{self.path}:{int(self.line_numbers[row])}: column {COLUMNS[col]}: "
                f"{self.values[row, col]:g} is not a whole number of counts in "
                f"[{_INT16.min}, {_INT16.max}]"
            )
        return self.values.astype(np.int16)


def _fields(line: str) -> list[str]:
    """Comma-separated fields with one trailing empty field (trailing comma) removed."""
    parts = [p.strip() for p in line.rstrip("\r\n").split(",")]
    if len(parts) > 1 and parts[-1] == "":
        parts.pop()
    return parts


def parse_stamp_ns(text: str) -> int:
    """POSIX seconds (text) as integer nanoseconds, exact for plain decimals."""
    m = _DECIMAL.match(text)
    if m:
        frac = (m.group(2) or "")[:9].ljust(9, "0")
        return int(m.group(1)) * 1_000_000_000 + int(frac)
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(f"non-finite timestamp {text!r}")
    return round(value * 1e9)


def label_from_name(path: Path) -> tuple[str, int] | None:
    """(label 'matX', trial number N) from a dataset file name ``matX_N_bio.csv``."""
    m = _NAME_PATTERN.match(path.stem)
    if m is None:
        return None
    return f"mat{int(m.group(1))}", int(m.group(2))


def read_csv_recording(path: str | Path) -> CsvRecording:
    """One CSV file, checked line by line.

    Raises RecordingError naming the file and line for an unknown header, a wrong number
    of values, a non-numeric or non-finite value, or a file without data lines.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise RecordingError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise RecordingError(f"{path}: cannot read ({exc})") from None
    lines = text.splitlines()
    if not lines or not lines[0].strip():
        raise RecordingError(f"{path}:1: empty file (expected header {','.join(CSV_HEADER)})")
    header = tuple(_fields(lines[0]))
    if header != CSV_HEADER:
        raise RecordingError(
            f"{path}:1: unknown CSV layout; expected header "
            f"{','.join(CSV_HEADER)}, got {','.join(header)[:200]}"
        )
    stamps: list[int] = []
    rows: list[list[float]] = []
    numbers: list[int] = []
    for lineno, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        fields = _fields(line)
        if len(fields) != _N_FIELDS:
            raise RecordingError(
                f"{path}:{lineno}: expected {_N_FIELDS} values (timestamp + {N_COLUMNS} "
                f"columns), got {len(fields)}"
            )
        try:
            stamps.append(parse_stamp_ns(fields[0]))
        except ValueError:
            raise RecordingError(
                f"{path}:{lineno}: column timestamp: not a number: {fields[0]!r}"
            ) from None
        row: list[float] = []
        for name, field in zip(COLUMNS, fields[1:], strict=True):
            try:
                value = float(field)
            except ValueError:
                raise RecordingError(
                    f"{path}:{lineno}: column {name}: not a number: {field!r}"
                ) from None
            if not math.isfinite(value):
                raise RecordingError(f"{path}:{lineno}: column {name}: non-finite {field!r}")
            row.append(value)
        rows.append(row)
        numbers.append(lineno)
    if not rows:
        raise RecordingError(f"{path}: no data lines after the header (empty window)")
    parsed = label_from_name(path)
    label, trial = parsed if parsed is not None else (path.stem, 0)
    return CsvRecording(
        path=path,
        values=np.asarray(rows, dtype=np.float64),
        stamps_ns=np.asarray(stamps, dtype=np.int64),
        line_numbers=np.asarray(numbers, dtype=np.int64),
        label=label,
        trial=trial,
    )


def first_non_increasing(stamps_ns: npt.NDArray[np.int64]) -> int | None:
    """Index of the first stamp not after its predecessor, or None when they strictly rise
    (a stream replayed by its stamps would reorder or drop such frames)."""
    bad = np.flatnonzero(np.diff(stamps_ns) <= 0)
    return int(bad[0]) + 1 if bad.size else None
