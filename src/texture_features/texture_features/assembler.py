"""Trial assembly from a stream of frames and trial events (live node and bag reader).

Frames (stamp, (5, 44)) and start/end events may arrive dropped, duplicated
or out of order. Frames are buffered by stamp; an ended trial is emitted once
the stream has moved ``grace_s`` past its end (a frame stamped at or after
end + grace arrived, or ``poll(now)`` says so, or ``flush()``), so frames that
arrive late but are stamped inside the trial are still used. The window is
the sliding fingers' frames with stamps in [start, end], sorted by stamp.
``missing_fraction`` counts lost frames from the stamps themselves: a gap of k
frame periods between neighbours lost k - 1 frames, and a gap of at least k
periods (less ``EDGE_TOLERANCE`` of one, for stamp jitter) between the trial's start
or end and its first or last frame lost k, so events off the frame grid count no
phantom loss unless they fall just before a frame slot; the fraction is
lost / (lost + received). One lost frame is therefore always seen, whatever the
trial's length (a window [start, end] on the frame grid holds duration x rate + 1
frames).

Memory stays bounded: frames older than every open trial and older than
``retention_s`` before the newest frame are dropped, and a trial open longer
than ``max_trial_s`` is abandoned.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass
from typing import Final

import numpy as np
import numpy.typing as npt
from tactile_common.layout import FRAME_RATE_HZ, N_COLUMNS, N_FINGERS, finger_index

from texture_features.errors import ConfigError, WindowError
from texture_features.events import StampedTrialEvent
from texture_features.trial import TrialWindow

_NS: Final[int] = 1_000_000_000
EDGE_TOLERANCE: Final[float] = 0.1
"""Fraction of a period by which an edge gap may fall short of k periods and still count k:
frame stamps jitter by up to this much; an event stamped off the frame grid less than this
before a frame slot counts that slot as lost (the simulator stamps events on frames)."""


@dataclass(frozen=True)
class AssemblerConfig:
    """Timing parameters of the assembler (seconds)."""

    frame_rate_hz: float = FRAME_RATE_HZ
    """Nominal frame rate (Hz): the period that counts lost frames from stamp gaps."""
    grace_s: float = 0.0
    """How far the stream must move past a trial's end before the trial is emitted."""
    retention_s: float = 1.0
    """How long before the newest frame a frame outside every open trial is still kept."""
    max_trial_s: float = 60.0
    """A trial open longer than this is abandoned."""

    def __post_init__(self) -> None:
        for name in ("frame_rate_hz", "max_trial_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(f"assembler {name} must be positive, got {value}")
        for name in ("grace_s", "retention_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ConfigError(f"assembler {name} must be >= 0, got {value}")


@dataclass
class AssemblerStats:
    """Counters for diagnostics (the node publishes them, the bag reader reports them)."""

    frames_received: int = 0
    """Well-formed frames given to the assembler, kept or not."""
    duplicate_frames: int = 0
    """Frames whose stamp was already buffered: ignored."""
    late_frames_dropped: int = 0
    """Frames stamped more than retention_s before the newest frame and before the start of
    every open or pending trial: no window can use them, so they are ignored."""
    unmatched_ends: int = 0
    """End events of trials not open (never started, already ended or abandoned)."""
    restarted_trials: int = 0
    """Start events for a trial id already open: the later start wins."""
    abandoned_trials: int = 0
    """Trials open longer than max_trial_s: dropped without a window."""
    trials_emitted: int = 0
    """Windows handed out, one per ended trial."""


@dataclass
class _Trial:
    trial_id: int
    start_ns: int
    label: str
    fingers: tuple[str, ...]
    end_ns: int | None = None


class TrialAssembler:
    """Buffers frames by stamp and emits one TrialWindow per ended trial."""

    def __init__(self, config: AssemblerConfig | None = None, source: str = "") -> None:
        self.config = AssemblerConfig() if config is None else config
        self.source = source
        self.stats = AssemblerStats()
        self._frames: dict[int, npt.NDArray[np.float64]] = {}
        self._heap: list[int] = []
        self._open: dict[int, _Trial] = {}
        self._ended: list[_Trial] = []
        self._latest_ns: int | None = None
        self._grace_ns = round(self.config.grace_s * _NS)
        self._retention_ns = round(self.config.retention_s * _NS)
        self._max_trial_ns = round(self.config.max_trial_s * _NS)

    @property
    def buffered_frames(self) -> int:
        """Number of frames currently held."""
        return len(self._frames)

    @property
    def open_trials(self) -> tuple[int, ...]:
        """Ids of trials started and not yet ended."""
        return tuple(self._open)

    @property
    def pending_trials(self) -> tuple[int, ...]:
        """Ids of trials ended but not yet emitted (waiting for the grace period)."""
        return tuple(t.trial_id for t in self._ended)

    # ------------------------------------------------------------ input

    def add_frame(self, stamp_ns: int, frame: npt.ArrayLike) -> list[TrialWindow]:
        """Buffer one (5, 44) frame; returns the trials this frame completes."""
        f = np.array(frame, dtype=np.float64)
        if f.shape != (N_FINGERS, N_COLUMNS):
            raise WindowError(
                f"frame at stamp {stamp_ns} ns: expected shape ({N_FINGERS}, {N_COLUMNS}), "
                f"got {f.shape}"
            )
        if not np.isfinite(f).all():
            raise WindowError(f"frame at stamp {stamp_ns} ns: NaN or infinite values")
        stamp = int(stamp_ns)
        self.stats.frames_received += 1
        if stamp < self._horizon():
            self.stats.late_frames_dropped += 1
            return []
        if stamp in self._frames:
            self.stats.duplicate_frames += 1
            return []
        self._frames[stamp] = f
        heapq.heappush(self._heap, stamp)
        if self._latest_ns is None or stamp > self._latest_ns:
            self._latest_ns = stamp
        self._abandon_stale()
        ready = self._take_ready(self._latest_ns)
        self._prune()
        return ready

    def add_event(self, event: StampedTrialEvent) -> list[TrialWindow]:
        """Register a start or end event; returns the trials now complete."""
        if event.is_start:
            if event.trial_id in self._open:
                self.stats.restarted_trials += 1
            self._open[event.trial_id] = _Trial(
                event.trial_id, event.stamp_ns, event.label, event.sliding_fingers
            )
        else:
            trial = self._open.pop(event.trial_id, None)
            if trial is None:
                self.stats.unmatched_ends += 1
                return []
            trial.end_ns = max(event.stamp_ns, trial.start_ns)
            if event.label:
                trial.label = event.label
            if event.sliding_fingers:
                trial.fingers = event.sliding_fingers
            self._ended.append(trial)
            self._ended.sort(key=lambda t: (t.end_ns or 0, t.trial_id))
        ready = self._take_ready(self._latest_ns)
        self._prune()
        return ready

    def poll(self, now_ns: int) -> list[TrialWindow]:
        """Trials whose end + grace is at or before now_ns (call from a timer)."""
        ready = self._take_ready(int(now_ns))
        self._prune()
        return ready

    def flush(self) -> list[TrialWindow]:
        """Every ended trial, regardless of the grace period (end of a bag)."""
        ready = [self._emit(t) for t in self._ended]
        self._ended = []
        self._prune()
        return ready

    def reset(self) -> None:
        """Forget every frame and trial (e.g. after the clock jumped back)."""
        self._frames.clear()
        self._heap.clear()
        self._open.clear()
        self._ended.clear()
        self._latest_ns = None

    # --------------------------------------------------------- internals

    def _horizon(self) -> int:
        """Frames stamped before this are no longer needed."""
        if self._latest_ns is None:
            return -(2**63)
        keep = [self._latest_ns - self._retention_ns]
        keep += [t.start_ns for t in self._open.values()]
        keep += [t.start_ns for t in self._ended]
        return min(keep)

    def _prune(self) -> None:
        horizon = self._horizon()
        while self._heap and self._heap[0] < horizon:
            del self._frames[heapq.heappop(self._heap)]

    def _abandon_stale(self) -> None:
        if self._latest_ns is None:
            return
        limit = self._latest_ns - self._max_trial_ns
        stale = [tid for tid, t in self._open.items() if t.start_ns < limit]
        for tid in stale:
            del self._open[tid]
            self.stats.abandoned_trials += 1

    def _take_ready(self, now_ns: int | None) -> list[TrialWindow]:
        if now_ns is None or not self._ended:
            return []
        ready: list[_Trial] = []
        waiting: list[_Trial] = []
        for t in self._ended:
            (ready if (t.end_ns or 0) + self._grace_ns <= now_ns else waiting).append(t)
        self._ended = waiting
        return [self._emit(t) for t in ready]

    def _emit(self, trial: _Trial) -> TrialWindow:
        end = trial.start_ns if trial.end_ns is None else trial.end_ns
        stamps = sorted(s for s in self._frames if trial.start_ns <= s <= end)
        cols = [finger_index(f) for f in trial.fingers]
        if stamps:
            window = np.stack([self._frames[s][cols] for s in stamps])
        else:
            window = np.zeros((0, len(cols), N_COLUMNS))
        missing = _missing_fraction(stamps, trial.start_ns, end, _NS / self.config.frame_rate_hz)
        self.stats.trials_emitted += 1
        return TrialWindow(
            window=window,
            trial_id=trial.trial_id,
            label=trial.label,
            fingers=trial.fingers,
            missing_fraction=missing,
            source=self.source,
            stamps_ns=np.asarray(stamps, dtype=np.int64),
        )


def _missing_fraction(stamps: list[int], start_ns: int, end_ns: int, period_ns: float) -> float:
    """Share of the frames a window [start, end] should hold that never arrived."""
    if not stamps:
        return 1.0
    steps = np.diff(np.asarray(stamps, dtype=np.int64)) / period_ns
    lost = float(np.maximum(np.rint(steps) - 1.0, 0.0).sum())
    lost += math.floor((stamps[0] - start_ns) / period_ns + EDGE_TOLERANCE)
    lost += math.floor((end_ns - stamps[-1]) / period_ns + EDGE_TOLERANCE)
    return lost / (lost + len(stamps))
