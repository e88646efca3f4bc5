"""Reader for one-trial CSV files in the real dataset's layout (``matX_N_bio.csv``).

Header ``timestamp,tdc,tac,pdc,pac1..pac22,ele1..ele19``; one line per frame,
usually with a trailing comma. Every problem is reported with the file and the
1-based line number, because these files come from outside the project.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Final

import numpy as np
from tactile_common.layout import COLUMNS, N_COLUMNS, finger_index

from texture_features.errors import SourceFormatError
from texture_features.trial import TrialWindow

CSV_HEADER: Final[tuple[str, ...]] = ("timestamp", *COLUMNS)
_N_FIELDS: Final[int] = len(CSV_HEADER)
_NAME_PATTERN: Final[re.Pattern[str]] = re.compile(r"^mat(\d+)_(\d+)_bio$")
_DECIMAL: Final[re.Pattern[str]] = re.compile(r"^(\d+)(?:\.(\d*))?$")


def _fields(line: str) -> list[str]:
    """Comma-separated fields with one trailing empty field (trailing comma) removed."""
    parts = [p.strip() for p in line.rstrip("\r\n").split(",")]
    if len(parts) > 1 and parts[-1] == "":
        parts.pop()
    return parts


def _stamp_ns(text: str) -> int:
    """POSIX seconds as integer nanoseconds, exact for plain decimals."""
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


def read_csv_trial(
    path: str | Path,
    *,
    finger: str = "ff",
    label: str | None = None,
    trial_id: int | None = None,
) -> TrialWindow:
    """One CSV file as a one-finger TrialWindow.

    label and trial_id default to ``matX`` and N from a ``matX_N_bio.csv``
    name (else the file stem and 0). Raises SourceFormatError naming the file
    and line for an unknown header, a wrong number of values, a non-numeric
    or non-finite value, or a file without data lines.
    """
    path = Path(path)
    finger_index(finger)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SourceFormatError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SourceFormatError(f"{path}: cannot read ({exc})") from None
    lines = text.splitlines()
    if not lines or not lines[0].strip():
        raise SourceFormatError(f"{path}:1: empty file (expected header {','.join(CSV_HEADER)})")
    header = tuple(_fields(lines[0]))
    if header != CSV_HEADER:
        raise SourceFormatError(
            f"{path}:1: unknown CSV layout; expected header "
            f"{','.join(CSV_HEADER)}, got {','.join(header)[:200]}"
        )
    stamps: list[int] = []
    rows: list[list[float]] = []
    for lineno, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        fields = _fields(line)
        if len(fields) != _N_FIELDS:
            raise SourceFormatError(
                f"{path}:{lineno}: expected {_N_FIELDS} values (timestamp + {N_COLUMNS} "
                f"columns), got {len(fields)}"
            )
        try:
            stamps.append(_stamp_ns(fields[0]))
        except ValueError:
            raise SourceFormatError(
                f"{path}:{lineno}: column timestamp: not a number: {fields[0]!r}"
            ) from None
        row: list[float] = []
        for name, field in zip(COLUMNS, fields[1:], strict=True):
            try:
                value = float(field)
            except ValueError:
                raise SourceFormatError(
                    f"{path}:{lineno}: column {name}: not a number: {field!r}"
                ) from None
            if not math.isfinite(value):
                raise SourceFormatError(f"{path}:{lineno}: column {name}: non-finite {field!r}")
            row.append(value)
        rows.append(row)
    if not rows:
        raise SourceFormatError(f"{path}: no data lines after the header (empty window)")
    parsed = label_from_name(path)
    default_label, default_trial = parsed if parsed is not None else (path.stem, 0)
    return TrialWindow(
        window=np.asarray(rows, dtype=np.float64)[:, None, :],
        trial_id=default_trial if trial_id is None else trial_id,
        label=default_label if label is None else label,
        fingers=(finger,),
        source=str(path),
        stamps_ns=np.asarray(stamps, dtype=np.int64),
    )
