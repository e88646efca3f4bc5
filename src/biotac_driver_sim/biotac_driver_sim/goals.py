"""Explore goals over the scheduler: which trials a goal owns, which have ended, cancelling.

The explore_object action's bookkeeping without rclpy. The frame timer calls :meth:`tick`
(the scheduler's next tick, and the end events filed to their goals); an action's execute
thread calls :meth:`start`, then :meth:`wait` for the goal's next ended trials, and
:meth:`cancel` or :meth:`finish`. One lock guards the scheduler, so the explore service,
the goals and the timer may run on different executor threads.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Hashable
from dataclasses import dataclass, field

from biotac_driver_sim.errors import SimulatorError
from biotac_driver_sim.stream import ExplorationScheduler, Submission, Tick

MAX_ACTIVE_GOALS = 4
"""Explore goals running at once; more are rejected (each one waits on an executor thread)."""
STALL_MARGIN_S = 30.0
"""Wall seconds a goal may overrun its expected duration before it is aborted."""


@dataclass(frozen=True)
class TrialDone:
    """One of a goal's trials reached its end event: ``done`` of ``total`` have ended."""

    trial_id: int
    done: int
    total: int


@dataclass
class _Goal:
    trial_ids: tuple[int, ...]
    ended: list[int] = field(default_factory=list)
    unread: list[TrialDone] = field(default_factory=list)


class ExploreGoals:
    """Thread-safe registry of the running explore goals of one scheduler."""

    def __init__(self, scheduler: ExplorationScheduler, time_scale: float = 1.0) -> None:
        self.scheduler = scheduler
        self.time_scale = time_scale
        self._cond = threading.Condition()
        self._goals: dict[Hashable, _Goal] = {}
        self._owner: dict[int, Hashable] = {}

    def submit(self, object_name: str, n_trials: int, publish_label: bool,
               request_id: str = "") -> Submission:
        """The scheduler's submit under the lock (the explore service's path)."""
        with self._cond:
            return self.scheduler.submit(object_name, n_trials, publish_label, request_id)

    @property
    def pending_trials(self) -> int:
        with self._cond:
            return self.scheduler.pending_trials

    @property
    def active(self) -> int:
        """Goals started and not yet finished."""
        with self._cond:
            return len(self._goals)

    def start(self, key: Hashable, object_name: str, n_trials: int,
              publish_label: bool) -> tuple[tuple[int, ...], float]:
        """Queue the goal's trials; returns their ids and the wall seconds until the goal
        should have ended at the latest (the trials queued before it included).

        Raises SimulatorError (nothing queued) for a bad request, a key already running or
        more than MAX_ACTIVE_GOALS goals.
        """
        with self._cond:
            if key in self._goals:
                raise SimulatorError(f"goal {key!r} is already running")
            if len(self._goals) >= MAX_ACTIVE_GOALS:
                raise SimulatorError(
                    f"{len(self._goals)} explore goals are running, at most "
                    f"{MAX_ACTIVE_GOALS}: wait for one to finish")
            ahead = self.scheduler.pending_trials + 1  # +1: the trial that may be running
            ids = self.scheduler.submit(object_name, n_trials, publish_label).trial_ids
            self._goals[key] = _Goal(ids)
            for i in ids:
                self._owner[i] = key
        budget = (ahead + len(ids)) * self.scheduler.trial_s / self.time_scale
        return ids, 2.0 * budget + STALL_MARGIN_S

    def tick(self) -> Tick:
        """The scheduler's next tick; its end events are filed to their goals."""
        with self._cond:
            tick = self.scheduler.tick()
            woke = False
            for event in tick.events:
                if event.phase != "end":
                    continue
                key = self._owner.pop(event.trial_id, None)
                goal = self._goals.get(key) if key is not None else None
                if goal is None:
                    continue
                goal.ended.append(event.trial_id)
                goal.unread.append(
                    TrialDone(event.trial_id, len(goal.ended), len(goal.trial_ids)))
                woke = True
            if woke:
                self._cond.notify_all()
        return tick

    def wait(self, key: Hashable, timeout_s: float) -> list[TrialDone]:
        """The goal's trials that ended since the last call, waiting up to ``timeout_s``
        for one; empty on timeout."""
        deadline = time.monotonic() + timeout_s
        with self._cond:
            goal = self._goals[key]
            while not goal.unread:
                left = deadline - time.monotonic()
                if left <= 0:
                    return []
                self._cond.wait(left)
            out, goal.unread = goal.unread, []
            return out

    def complete(self, key: Hashable) -> bool:
        """Whether every trial of the goal has ended."""
        with self._cond:
            goal = self._goals[key]
            return len(goal.ended) == len(goal.trial_ids)

    def cancel(self, key: Hashable) -> tuple[int, ...]:
        """Drop the goal's trials that have not started; returns their ids. A trial already
        running finishes on the stream."""
        with self._cond:
            goal = self._goals.get(key)
            if goal is None:
                return ()
            return self.scheduler.cancel(goal.trial_ids)

    def finish(self, key: Hashable) -> tuple[int, ...]:
        """Forget the goal (its queued trials are dropped); returns the ids that ended."""
        with self._cond:
            goal = self._goals.pop(key, None)
            if goal is None:
                return ()
            self.scheduler.cancel(goal.trial_ids)
            for i in goal.trial_ids:
                self._owner.pop(i, None)
            return tuple(goal.ended)
