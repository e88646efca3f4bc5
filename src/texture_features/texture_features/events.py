"""Trial start/end events as received: what an ExplorationTrial message carries, as plain data.

The simulator's ``biotac_driver_sim.stream.TrialEvent`` is the same event before it is
published (phase "start"/"end", no stamp: its tick has the time); a StampedTrialEvent is
what the assembler windows frames by: the header stamp, the phase as the message's number,
and the label and sliding fingers checked.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final

from tactile_common.layout import FINGERS

from texture_features.errors import TrialEventError
from texture_features.names import known_subset

PHASE_START: Final[int] = 0
PHASE_END: Final[int] = 1


@dataclass(frozen=True)
class StampedTrialEvent:
    """Start or end of one trial; fingers are validated and stored in FINGERS order.

    On an end event, an empty label or finger list means "as at the start".
    """

    trial_id: int
    phase: int
    stamp_ns: int
    label: str = ""
    sliding_fingers: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        context = f"trial event (trial {self.trial_id})"
        if self.phase not in (PHASE_START, PHASE_END):
            raise TrialEventError(
                f"{context}: phase must be {PHASE_START} (start) or {PHASE_END} (end), "
                f"got {self.phase}"
            )
        if self.trial_id < 0:
            raise TrialEventError(f"{context}: trial id must be >= 0")
        if self.stamp_ns < 0:
            raise TrialEventError(f"{context}: negative stamp {self.stamp_ns}")
        fingers = known_subset(self.sliding_fingers, FINGERS, "finger", TrialEventError, context)
        if self.phase == PHASE_START and not fingers:
            raise TrialEventError(f"{context}: a start event needs at least one sliding finger")
        object.__setattr__(self, "sliding_fingers", fingers)

    @property
    def is_start(self) -> bool:
        """True for a start event."""
        return self.phase == PHASE_START
