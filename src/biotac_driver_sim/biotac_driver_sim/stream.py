"""The exploration protocol as a 100 Hz stream: what the ROS node publishes, tick by tick.

Requests (object, number of trials, whether to publish the label) are queued; each trial
runs rest -> approach -> slide -> release: the fingers are lifted and the sensors rest
(with noise and drift), the hand closes on the object, two fingers slide for the
configured time while three hold, and the hand opens again. Between requests the hand
keeps streaming resting frames. Everything is deterministic from the seed: trial ``i``
uses its own generator derived from ``(seed, i)``, so it does not depend on timing.

A request may carry a client-chosen ``request_id``: the scheduler remembers the last
``REMEMBERED_REQUESTS`` ids, and a repeat (a client retrying after a lost reply) gets the
trial ids of the first answer without queuing anything again.
"""

from __future__ import annotations

import math
from collections import OrderedDict, deque
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from typing import Final, Literal

import numpy as np
from numpy.typing import NDArray
from tactile_common.layout import FRAME_RATE_HZ, N_PAC, PAC, PAC_RATE_HZ

from biotac_driver_sim.config import SynthesisConfig
from biotac_driver_sim.errors import ConfigError, SimulatorError
from biotac_driver_sim.flat_slide import longest_window_s, trial_generator
from biotac_driver_sim.kinematics import JOINT_LOWER, JOINT_UPPER, rest_posture
from biotac_driver_sim.objects import ObjectLibrary
from biotac_driver_sim.sensor import DriftProcess, HandSensors, add_noise, quantise
from biotac_driver_sim.synthesis import DEFAULT_CONFIG, Trial

MAX_TRIALS_PER_REQUEST: Final[int] = 10000
MAX_PENDING_TRIALS: Final[int] = 100000
REMEMBERED_REQUESTS: Final[int] = 1000
"""How many request ids the scheduler remembers (oldest forgotten first)."""
MAX_REQUEST_ID_CHARS: Final[int] = 256
CONTACT_TRANSIENT_COUNTS: Final[float] = 400.0
"""PAC burst when a fingertip lands on (or leaves) the object."""

Phase = Literal["idle", "rest", "approach", "slide", "release"]


@dataclass(frozen=True)
class TrialEvent:
    """Start or end of a trial's sliding window; ``object_name`` is "" when withheld."""

    trial_id: int
    phase: Literal["start", "end"]
    object_name: str
    sliding_fingers: tuple[str, ...]
    holding_fingers: tuple[str, ...]


@dataclass(frozen=True)
class Tick:
    """One 100 Hz step: the (5, 44) int16 frame, 24 joint angles and any trial events."""

    index: int
    time_s: float
    frame: NDArray[np.int16]
    joint_positions: NDArray[np.float64]
    events: tuple[TrialEvent, ...]
    phase: Phase
    trial_id: int | None


@dataclass(frozen=True)
class Submission:
    """The answer to a request: its trial ids, and whether it repeated a remembered one."""

    trial_ids: tuple[int, ...]
    repeat: bool = False


@dataclass(frozen=True)
class _Remembered:
    """What a request id was first used for; the trial ids are ``first_id`` onwards."""

    object_name: str
    n_trials: int
    publish_label: bool
    first_id: int


@dataclass(frozen=True)
class _Job:
    trial_id: int
    object_name: str
    publish_label: bool


class ExplorationScheduler:
    """Queues exploration requests and produces the sensor stream one tick at a time.

    ``rest_s`` is how long the fingers stay lifted before each trial, ``approach_s`` and
    ``release_s`` how long closing and opening the hand take.
    """

    def __init__(
        self,
        library: ObjectLibrary,
        config: SynthesisConfig = DEFAULT_CONFIG,
        seed: int = 0,
        *,
        rest_s: float = 1.0,
        approach_s: float = 0.3,
        release_s: float = 0.3,
    ) -> None:
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise ConfigError(f"seed must be a non-negative integer, got {seed!r}")
        for name, value in (("rest_s", rest_s), ("approach_s", approach_s),
                            ("release_s", release_s)):
            if not (isinstance(value, int | float) and math.isfinite(value)
                    and 0.01 <= value <= 60.0):
                raise ConfigError(f"{name} must be in [0.01, 60] s, got {value!r}")
        self.library = library
        self.config = config
        self.seed = seed
        self._rest_frames = max(1, round(rest_s * FRAME_RATE_HZ))
        self._approach_frames = max(1, round(approach_s * FRAME_RATE_HZ))
        self._release_frames = max(1, round(release_s * FRAME_RATE_HZ))
        self._hand = HandSensors.from_seed(config.hand_seed)
        self._generate = trial_generator(library.protocol)
        self._rng = np.random.default_rng(np.random.SeedSequence([seed, 0x57EA4]))
        self._drift = DriftProcess(self._rng, config.drift_scale)
        self._queue: deque[_Job] = deque()
        self._requests: OrderedDict[str, _Remembered] = OrderedDict()
        self._next_id = 0
        self._index = 0
        self._rest_q = rest_posture()
        self._gen = self._run()

    # ---- requests ----------------------------------------------------------------------
    def request(
        self, object_name: str, n_trials: int, publish_label: bool = True, request_id: str = ""
    ) -> tuple[int, ...]:
        """Queue ``n_trials`` explorations of ``object_name``; returns their trial ids.

        See :meth:`submit`, which also says whether the request was a repeat.
        """
        return self.submit(object_name, n_trials, publish_label, request_id).trial_ids

    def submit(
        self, object_name: str, n_trials: int, publish_label: bool = True, request_id: str = ""
    ) -> Submission:
        """Queue ``n_trials`` explorations of ``object_name`` (see :meth:`request`).

        A non-empty ``request_id`` seen within the last ``REMEMBERED_REQUESTS`` ids with the
        same arguments queues nothing and answers the first answer's trial ids; with other
        arguments it is refused. Raises a ValueError subclass, leaving the queue unchanged,
        for an unknown object, a count outside [1, MAX_TRIALS_PER_REQUEST], a full queue or
        such a reused id. A refused request is not remembered.
        """
        if not isinstance(object_name, str):
            raise SimulatorError(f"object_name must be a string, got {type(object_name).__name__}")
        if not isinstance(request_id, str):
            raise SimulatorError(f"request_id must be a string, got {type(request_id).__name__}")
        if len(request_id) > MAX_REQUEST_ID_CHARS:
            raise SimulatorError(
                f"request_id has {len(request_id)} characters, at most {MAX_REQUEST_ID_CHARS} "
                "are allowed; use a shorter id (e.g. a UUID)"
            )
        spec = self.library[object_name]  # raises UnknownObjectError
        if isinstance(n_trials, bool) or not isinstance(n_trials, int | np.integer):
            raise SimulatorError(f"n_trials must be an integer, got {n_trials!r}")
        if not 1 <= int(n_trials) <= MAX_TRIALS_PER_REQUEST:
            raise SimulatorError(
                f"n_trials must be in [1, {MAX_TRIALS_PER_REQUEST}], got {int(n_trials)}"
            )
        if not isinstance(publish_label, bool | np.bool_):
            raise SimulatorError(f"publish_label must be a bool, got {publish_label!r}")
        n, label = int(n_trials), bool(publish_label)
        if request_id:
            seen = self._requests.get(request_id)
            if seen is not None:
                return self._repeat(request_id, seen, spec.name, n, label)
        if len(self._queue) + n > MAX_PENDING_TRIALS:
            raise SimulatorError(
                f"queue full: {len(self._queue)} trials pending, limit {MAX_PENDING_TRIALS}"
            )
        ids = tuple(range(self._next_id, self._next_id + n))
        self._queue.extend(_Job(i, spec.name, label) for i in ids)
        self._next_id += n
        if request_id:
            self._requests[request_id] = _Remembered(spec.name, n, label, ids[0])
            while len(self._requests) > REMEMBERED_REQUESTS:
                self._requests.popitem(last=False)
        return Submission(ids)

    def _repeat(
        self, request_id: str, seen: _Remembered, object_name: str, n: int, label: bool
    ) -> Submission:
        if (seen.object_name, seen.n_trials, seen.publish_label) != (object_name, n, label):
            raise SimulatorError(
                f"request_id {request_id!r} was already used for {seen.n_trials} trial(s) of "
                f"{seen.object_name!r} (publish_label {str(seen.publish_label).lower()}), "
                f"not {n} of {object_name!r} (publish_label {str(label).lower()}); "
                "a retry must repeat the same request, a new request needs a new request_id"
            )
        self._requests.move_to_end(request_id)
        return Submission(tuple(range(seen.first_id, seen.first_id + seen.n_trials)), True)

    @property
    def pending_trials(self) -> int:
        """Trials queued and not yet started."""
        return len(self._queue)

    def clear(self) -> int:
        """Drop every queued trial that has not started; returns how many were dropped."""
        dropped = len(self._queue)
        self._queue.clear()
        return dropped

    def cancel(self, trial_ids: Iterable[int]) -> tuple[int, ...]:
        """Drop the queued trials among ``trial_ids`` (a trial already running goes on to its
        end); returns the ids dropped, in queue order. Other requests' trials keep their
        place."""
        wanted = set(trial_ids)
        dropped = tuple(job.trial_id for job in self._queue if job.trial_id in wanted)
        if dropped:
            self._queue = deque(job for job in self._queue if job.trial_id not in wanted)
        return dropped

    @property
    def trial_s(self) -> float:
        """Simulated seconds one trial takes at most: rest, approach, slide and release."""
        frames = self._rest_frames + self._approach_frames + self._release_frames
        return frames / FRAME_RATE_HZ + longest_window_s(self.library.protocol, self.config)

    # ---- streaming ---------------------------------------------------------------------
    @property
    def time_s(self) -> float:
        """Simulated time of the next tick."""
        return self._index / FRAME_RATE_HZ

    def tick(self) -> Tick:
        """Produce the next 100 Hz tick."""
        return next(self._gen)

    def __iter__(self) -> Iterator[Tick]:
        return self._gen

    def _emit(
        self,
        frame: NDArray[np.int16],
        joints: NDArray[np.float64],
        phase: Phase,
        trial_id: int | None,
        events: tuple[TrialEvent, ...] = (),
    ) -> Tick:
        tick = Tick(
            index=self._index,
            time_s=self._index / FRAME_RATE_HZ,
            frame=frame,
            joint_positions=joints,
            events=events,
            phase=phase,
            trial_id=trial_id,
        )
        self._index += 1
        self._drift.step(self._rng, 1.0 / FRAME_RATE_HZ)
        return tick

    def _resting_levels(self) -> NDArray[np.float64]:
        levels: NDArray[np.float64] = self._hand.resting + self._drift.offset
        return levels

    def _resting_frame(self) -> NDArray[np.int16]:
        levels = self._resting_levels()[None].copy()
        add_noise(levels, self._rng, self.config.noise_scale)
        frame: NDArray[np.int16] = quantise(levels)[0]
        return frame

    def _joint_noise(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        out: NDArray[np.float64] = np.clip(
            q + self._rng.normal(0.0, 0.002, q.shape), JOINT_LOWER, JOINT_UPPER
        )
        return out

    def _run(self) -> Iterator[Tick]:
        while True:
            if not self._queue:
                rest_q = self._joint_noise(self._rest_q)
                yield self._emit(self._resting_frame(), rest_q, "idle", None)
                continue
            job = self._queue.popleft()
            for _ in range(self._rest_frames):
                yield self._emit(
                    self._resting_frame(), self._joint_noise(self._rest_q), "rest", job.trial_id
                )
            trial_rng = np.random.default_rng(np.random.SeedSequence([self.seed, job.trial_id]))
            trial = self._generate(
                self.library[job.object_name], trial_rng, self.config,
                resting=self._resting_levels(),
            )
            yield from self._transition(trial, job.trial_id, closing=True)
            label = job.object_name if job.publish_label else ""
            for i in range(trial.n_frames):
                events: tuple[TrialEvent, ...] = ()
                if i == 0:
                    events += (self._event(job.trial_id, "start", label, trial),)
                if i == trial.n_frames - 1:
                    events += (self._event(job.trial_id, "end", label, trial),)
                yield self._emit(
                    trial.frames[i], trial.joint_positions[i], "slide", job.trial_id, events
                )
            self._drift.shift(trial.parameters.drift.change)
            yield from self._transition(trial, job.trial_id, closing=False)

    @staticmethod
    def _event(
        trial_id: int, phase: Literal["start", "end"], label: str, trial: Trial
    ) -> TrialEvent:
        return TrialEvent(trial_id, phase, label, trial.sliding_fingers, trial.holding_fingers)

    def _transition(self, trial: Trial, trial_id: int, *, closing: bool) -> Iterator[Tick]:
        """Approach (closing) or release: contact levels and joints blend between rest and
        the trial's first/last frame; the PAC rings once when the skin lands or lifts."""
        n = self._approach_frames if closing else self._release_frames
        contact = trial.frames[0 if closing else -1].astype(np.float64)
        q_contact = trial.joint_positions[0 if closing else -1]
        contact_at = n // 2
        t = np.arange(N_PAC) / PAC_RATE_HZ
        burst = CONTACT_TRANSIENT_COUNTS * np.exp(-t / 0.004) * np.sin(2 * np.pi * 250.0 * t)
        for i in range(n):
            s = (i + 1) / n if closing else 1.0 - (i + 1) / n
            blend = s * s * (3.0 - 2.0 * s)
            rest = self._resting_levels()
            in_contact = (i >= contact_at) if closing else (i < contact_at)
            levels = rest.copy()
            if in_contact:
                levels[:, :PAC.start] += blend * (contact[:, :PAC.start] - rest[:, :PAC.start])
                levels[:, PAC.stop :] += blend * (contact[:, PAC.stop :] - rest[:, PAC.stop :])
            if i == contact_at:
                levels[:, PAC] += (burst if closing else -burst)[None, :]
            frame = levels[None]
            add_noise(frame, self._rng, self.config.noise_scale)
            joints = self._rest_q + blend * (q_contact - self._rest_q)
            yield self._emit(
                quantise(frame)[0], self._joint_noise(joints),
                "approach" if closing else "release", trial_id,
            )

