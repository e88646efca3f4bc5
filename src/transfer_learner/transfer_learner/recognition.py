"""A recognise-object goal without rclpy: its trials, their descriptors, timeouts, scores.

The recognize_object action explores the object, waits for the goal's own descriptors
(matched by trial id) and answers from the learner. :class:`RecognitionGoal` is that wait:
other threads report what happens (a trial ended, the exploration finished, a descriptor
arrived) and the goal's execute thread takes the next descriptor to answer, or the reason
the goal must stop: a descriptor not there within ``descriptor_timeout_s`` of its trial's
end (named by trial id), an exploration that failed or made no progress for ``stall_s``.
:func:`combine` averages the trials' answers into the goal's one answer.
"""

from __future__ import annotations

import math
import threading
import time
from collections import OrderedDict
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Generic, TypeVar

from transfer_learner.results import Classification

T = TypeVar("T")

EARLY_DESCRIPTORS = 256
"""Descriptors kept whose trial has not (yet) been reported ended to the goal: a descriptor
may overtake the exploration's feedback of its trial."""


def combine(answers: Sequence[Classification], unknown_threshold: float) -> Classification:
    """Average the trials' scores per class (a class learned during the goal is averaged
    over the trials after it); the winner, its softmax confidence and the unknown test are
    those of one classification, applied to the means. The prior weights stay empty: they
    explain one classification, not a mean."""
    if not answers:
        raise ValueError("no trial was answered")
    sums: dict[str, float] = {}
    counts: dict[str, int] = {}
    for answer in answers:
        for name, score in zip(answer.classes, answer.scores, strict=True):
            sums[name] = sums.get(name, 0.0) + score
            counts[name] = counts.get(name, 0) + 1
    classes = tuple(sums)
    scores = tuple(sums[c] / counts[c] for c in classes)
    win = max(range(len(scores)), key=scores.__getitem__)
    top = scores[win]
    confidence = 1.0 / sum(math.exp(s - top) for s in scores)
    return Classification(classes[win], classes, scores, confidence, top < unknown_threshold,
                          (), ())


@dataclass(frozen=True)
class Next(Generic[T]):
    """What the execute thread does next: answer ``item`` (the descriptor of ``trial_id``),
    stop with ``failure``, finish (``done``), or nothing yet (all None/False)."""

    trial_id: int | None = None
    item: T | None = None
    failure: str = ""
    done: bool = False


class RecognitionGoal(Generic[T]):
    """The trials of one goal and their descriptors; thread-safe."""

    def __init__(self, n_trials: int, descriptor_timeout_s: float, stall_s: float,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.n_trials = n_trials
        self.descriptor_timeout_s = descriptor_timeout_s
        self.stall_s = stall_s
        self._clock = clock
        self._cond = threading.Condition()
        self._due: OrderedDict[int, float] = OrderedDict()  # ended, not answered: deadline
        self._items: dict[int, T] = {}
        self._early: OrderedDict[int, T] = OrderedDict()
        self._answered: list[int] = []
        self._trial_ids: tuple[int, ...] | None = None
        self._failure = ""
        self._progress = clock()

    # -- reported by other threads ---------------------------------------------------
    def trial_ended(self, trial_id: int) -> None:
        """The exploration reports a trial of this goal at its end event."""
        with self._cond:
            self._end(trial_id)
            self._cond.notify_all()

    def exploration_finished(self, success: bool, message: str,
                             trial_ids: Sequence[int]) -> None:
        """The exploration's result: on success every trial id (an end not reported is
        taken as ended now); otherwise the reason, which stops the goal."""
        with self._cond:
            if success:
                self._trial_ids = tuple(trial_ids)
                for i in trial_ids:
                    self._end(i)
            elif not self._failure:
                self._failure = f"the exploration failed: {message}"
            self._cond.notify_all()

    def descriptor(self, trial_id: int, item: T) -> None:
        """A descriptor arrived (any trial: those of other goals are kept a while too)."""
        with self._cond:
            if trial_id in self._due:
                self._items[trial_id] = item
            elif trial_id not in self._answered:
                self._early[trial_id] = item
                while len(self._early) > EARLY_DESCRIPTORS:
                    self._early.popitem(last=False)
            self._cond.notify_all()

    def fail(self, reason: str) -> None:
        """Stop the goal from outside (e.g. the exploration's result never came)."""
        with self._cond:
            if not self._failure:
                self._failure = reason
            self._cond.notify_all()

    def _end(self, trial_id: int) -> None:
        if trial_id in self._due or trial_id in self._answered:
            return
        self._progress = self._clock()
        self._due[trial_id] = self._progress + self.descriptor_timeout_s
        early = self._early.pop(trial_id, None)
        if early is not None:
            self._items[trial_id] = early

    # -- the execute thread --------------------------------------------------------------
    @property
    def answered(self) -> tuple[int, ...]:
        with self._cond:
            return tuple(self._answered)

    def mark_answered(self, trial_id: int) -> None:
        with self._cond:
            self._due.pop(trial_id, None)
            self._items.pop(trial_id, None)
            self._answered.append(trial_id)
            self._progress = self._clock()

    def next(self, timeout_s: float) -> Next[T]:
        """Wait up to ``timeout_s`` for something to do (see :class:`Next`)."""
        with self._cond:
            self._cond.wait_for(lambda: self._ready() is not None, timeout_s)
            step = self._ready()
            return step if step is not None else Next()

    def _ready(self) -> Next[T] | None:
        for trial_id in self._due:  # trial order: the first ended, first answered
            if trial_id in self._items:
                return Next(trial_id, self._items[trial_id])
        if self._failure:
            return Next(failure=self._failure)
        now = self._clock()
        late = [i for i, due in self._due.items() if now > due]
        if late:
            return Next(failure=(
                f"no descriptor for trial(s) {', '.join(map(str, late))} on "
                f"/texture_features/descriptors within {self.descriptor_timeout_s:g} s of the "
                "trial's end: is texture_features_node running and receiving /rh/tactile? "
                "The learner is unchanged by the missing trials; send the goal again"))
        if self._trial_ids is not None and not self._due:
            return Next(done=True)
        if not self._due and now - self._progress > self.stall_s:
            return Next(failure=(
                f"the exploration reported no ended trial for {self.stall_s:g} s "
                f"({len(self._answered)} of {self.n_trials} answered): is the hand's driver "
                "running?"))
        return None
