"""Reader for the real BioTac_slide_20_50 dataset npz (20 materials x 50 trials).

The file is read in place (never copied into the project) by tactile_common's one npz
reader (``tactile_common.recordings``); each trial becomes a one-finger TrialWindow so it
flows through the same descriptor core as the simulated and recorded trials.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tactile_common.layout import finger_index
from tactile_common.recordings import (
    DATASET_ENV,
    DATASET_FILE,
    NpzRecording,
    RecordingError,
    default_dataset_path,
)

from texture_features.errors import SourceFormatError
from texture_features.trial import TrialWindow

__all__ = ["DATASET_ENV", "DATASET_FILE", "RealDataset", "default_dataset_path"]


@dataclass(frozen=True, eq=False)
class RealDataset(NpzRecording):
    """The dataset arrays, validated; ``window(i)`` gives trial i as a TrialWindow."""

    finger: str = "ff"

    @classmethod
    def load(cls, path: str | Path, finger: str = "ff") -> RealDataset:
        """Load and validate the npz (allow_pickle=False); errors name the file and key."""
        finger_index(finger)
        try:
            dataset = super().load(path)
        except RecordingError as exc:
            raise SourceFormatError(str(exc)) from None
        return dataclasses.replace(dataset, finger=finger)

    def window(self, i: int) -> TrialWindow:
        """Trial i as a one-finger TrialWindow; an empty trial raises naming it."""
        try:
            frames, stamps = self.trial_frames(i)
        except RecordingError as exc:
            raise SourceFormatError(str(exc)) from None
        return TrialWindow(
            window=frames.astype(np.float64)[:, None, :],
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
