"""The unit every source yields: one trial's window of sliding fingers plus its metadata."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from texture_features.descriptors import DEFAULT_CONFIG, DescriptorConfig, window_descriptor
from texture_features.errors import WindowError


@dataclass(frozen=True, eq=False)
class TrialWindow:
    """One trial as the descriptor core sees it.

    ``window`` is (n_frames, n_fingers, 44) float64 for the fingers named in
    ``fingers`` (same order), finite: the sources that build it (assembler, dataset
    and CSV readers) check every frame as it enters, so the descriptor trusts it.
    ``stamps_ns`` holds one stamp per frame when the source has them.
    ``missing_fraction`` is the share of expected frames that never arrived (0 for
    file sources). ``source`` names where the trial came from, for error messages.
    """

    window: npt.NDArray[np.float64]
    trial_id: int
    label: str
    fingers: tuple[str, ...]
    missing_fraction: float = 0.0
    source: str = ""
    stamps_ns: npt.NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, dtype=np.int64))

    @property
    def context(self) -> str:
        """Human-readable location for error messages."""
        where = f"{self.source}: " if self.source else ""
        return f"{where}trial {self.trial_id}"

    @property
    def n_frames(self) -> int:
        """Number of frames in the window."""
        return int(self.window.shape[0])

    def descriptor(self, config: DescriptorConfig = DEFAULT_CONFIG) -> npt.NDArray[np.float64]:
        """Descriptor of this trial; errors name the trial and its source.

        A trial may end without frames (all lost): that is refused here, the one
        condition its source does not refuse.
        """
        if self.n_frames == 0:
            raise WindowError(f"{self.context}: empty window (no frames)")
        return window_descriptor(self.window, config, self.context)
