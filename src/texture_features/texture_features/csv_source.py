"""Reader for one-trial CSV files in the real dataset's layout (``matX_N_bio.csv``).

Header ``timestamp,tdc,tac,pdc,pac1..pac22,ele1..ele19``; one line per frame,
usually with a trailing comma. The file is read by tactile_common's one CSV reader
(``tactile_common.recordings``), which reports every problem with the file and the
1-based line number, because these files come from outside the project.
"""

from __future__ import annotations

from pathlib import Path

from tactile_common.layout import finger_index
from tactile_common.recordings import (
    CSV_HEADER,
    RecordingError,
    label_from_name,
    read_csv_recording,
)

from texture_features.errors import SourceFormatError
from texture_features.trial import TrialWindow

__all__ = ["CSV_HEADER", "label_from_name", "read_csv_trial"]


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
    finger_index(finger)
    try:
        recording = read_csv_recording(path)
    except RecordingError as exc:
        raise SourceFormatError(str(exc)) from None
    return TrialWindow(
        window=recording.values[:, None, :],
        trial_id=recording.trial if trial_id is None else trial_id,
        label=recording.label if label is None else label,
        fingers=(finger,),
        source=str(recording.path),
        stamps_ns=recording.stamps_ns,
    )
