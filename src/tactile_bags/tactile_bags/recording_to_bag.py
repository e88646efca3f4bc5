"""recording_to_bag: a BioTac recording as a rosbag2 bag the graph can replay.

Input: the real dataset's npz (all trials, or ``--materials`` / ``--trials``) or CSV files of
its layout (one trial a file, ``timestamp,tdc,tac,pdc,pac1..pac22,ele1..ele19``), read by
tactile_common's one reader of each format. What the bag holds:

- ``/rh/tactile``: one ``BiotacAll`` per recorded frame (tactile_common's encoder, frame id
  ``rh_distal``), header stamp = log time. The recorded channels fill the slot ``--finger``
  names; the other four fingers are *not in contact*: every channel 0 (the dataset's counts
  are offsets from each channel's resting level, so 0 is a finger at rest) and no event
  names them (``sliding_fingers`` is the recorded finger, ``holding_fingers`` is empty).
  The feature node windows only the sliding finger's slot, so it sees exactly the
  one-finger window the offline readers build.
- Timing: a trial keeps its recorded timing to the nanosecond (each stamp minus the
  trial's first is the recorded one minus the recorded first). The first trial starts at
  ``--start`` (POSIX seconds; default its own recorded time, so one converted trial keeps
  its recorded stamps); each next trial's first frame comes ``--gap`` seconds (default 1)
  after the previous trial's last frame, and the gap holds no frame. (The dataset's trials
  were recorded minutes to days apart, not in index order.)
- ``/exploration/trial``: a start and an end per trial, ``trial_id`` = the trial's index in
  the npz (as ``RealDataset`` numbers them) or the CSV file's position on the command line;
  header stamps = the trial's first and last frame's (as the simulator stamps its events),
  so the window [start, end] holds the trial's frames exactly; logged ``EVENT_MARGIN_NS``
  before the first and after the last frame, so a player publishes the start before the
  trial's frames and the end after them. ``object_name`` is the label (the material name
  for the npz, ``matX`` for ``matX_N_bio.csv``, else the file stem), empty with
  ``--no-labels``.
- ``/clock`` (``--clock``): a ``rosgraph_msgs/Clock`` every 10 ms of bag time from the first
  message to the last, gaps included.

Every input is read and checked before anything is written (missing file, unknown header,
a value that is no int16 count, timestamps that do not rise); the bag is written in a
temporary directory beside the output and renamed into place, so a refused or interrupted
conversion leaves nothing, and an existing path is never overwritten.
"""

from __future__ import annotations

import argparse
import heapq
import os
import shutil
import sys
import tempfile
from collections.abc import Collection, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Final

import numpy as np
import numpy.typing as npt
from rosbags.typesys.store import Typestore
from tactile_common.atomic_io import fsync_dir
from tactile_common.layout import FINGERS, FRAME_RATE_HZ, N_COLUMNS, N_FINGERS, finger_index
from tactile_common.messages import biotac_all_to_cdr
from tactile_common.recordings import (
    NpzRecording,
    RecordingError,
    first_non_increasing,
    parse_stamp_ns,
    read_csv_recording,
)
from tactile_common.topics import CLOCK as CLOCK_TOPIC
from tactile_common.topics import TACTILE as TACTILE_TOPIC
from tactile_common.topics import TRIAL as TRIAL_TOPIC
from tactile_common.typestore import (
    BIOTAC_ALL,
    EXPLORATION_TRIAL,
    exploration_trial_message,
    tactile_typestore,
)

from tactile_bags.bags import STORAGES, BagError, BagRecorder, TopicSpec

CLOCK: Final[str] = "rosgraph_msgs/msg/Clock"
FRAME_ID: Final[str] = "rh_distal"
DEFAULT_GAP_S: Final[float] = 1.0
MIN_GAP_S: Final[float] = 1.0 / FRAME_RATE_HZ
MAX_GAP_S: Final[float] = 3600.0
EVENT_MARGIN_NS: Final[int] = 1_000_000
"""How far before a trial's first frame its start event is logged (and after its last frame
its end event); less than half the smallest gap."""
CLOCK_PERIOD_NS: Final[int] = round(1e9 / FRAME_RATE_HZ)
_NS: Final[int] = 1_000_000_000
_MAX_STAMP_NS: Final[int] = (2**31 - 1) * _NS
"""A header stamp's seconds are an int32."""
_PHASE_START, _PHASE_END = 0, 1
_MAX_SELECTED: Final[int] = 100_000
"""Largest material index or trial number a selection may name."""


@dataclass(frozen=True, eq=False)
class RecordedTrial:
    """One trial to convert: its id and label, (n, 44) int16 frames and recorded stamps
    (strictly rising)."""

    trial_id: int
    label: str
    frames: npt.NDArray[np.int16]
    stamps_ns: npt.NDArray[np.int64]


def parse_numbers(text: str, what: str) -> list[int]:
    """``1,3-5`` -> [1, 3, 4, 5]; a RecordingError names the bad part."""
    numbers: list[int] = []
    for part in (p.strip() for p in text.split(",")):
        lo, sep, hi = part.partition("-")
        try:
            first = int(lo)
            last = int(hi) if sep else first
        except ValueError:
            raise RecordingError(
                f"{what}: {part!r} is not a number or a range like 3-5") from None
        if not 1 <= first <= last <= _MAX_SELECTED:
            raise RecordingError(
                f"{what}: {part!r} must be numbers in 1..{_MAX_SELECTED}, a range rising")
        numbers.extend(range(first, last + 1))
    return numbers


def npz_trials(
    path: str | Path,
    materials: Collection[int] | None = None,
    trials: Collection[int] | None = None,
) -> list[RecordedTrial]:
    """The dataset's trials in index order, optionally of some materials (1-based indices)
    and trial numbers only; refuses a selection naming what the file does not hold."""
    recording = NpzRecording.load(path)
    n_materials = len(recording.material_names)
    if materials is not None:
        unknown = sorted(set(materials) - set(range(1, n_materials + 1)))
        if unknown:
            raise RecordingError(
                f"{recording.path}: no material {', '.join(map(str, unknown))} "
                f"(materials are 1..{n_materials})")
    chosen = np.ones(recording.n_trials, dtype=bool)
    if materials is not None:
        chosen &= np.isin(recording.material, list(materials))
    if trials is not None:
        absent = sorted(set(trials) - set(recording.trial[chosen].tolist()))
        if absent:
            raise RecordingError(
                f"{recording.path}: no trial number {', '.join(map(str, absent))} in the "
                f"chosen materials (trial numbers are "
                f"{int(recording.trial.min())}..{int(recording.trial.max())})")
        chosen &= np.isin(recording.trial, list(trials))
    out: list[RecordedTrial] = []
    labels = recording.labels
    for i in np.flatnonzero(chosen).tolist():
        frames, stamps = recording.trial_frames(i)
        bad = first_non_increasing(stamps)
        if bad is not None:
            raise RecordingError(
                f"{recording.path}: {recording.describe(i)}: frame {bad}'s timestamp is not "
                f"after frame {bad - 1}'s (timestamps must rise within a trial)")
        out.append(RecordedTrial(i, labels[i], frames, stamps))
    return out


def csv_trials(paths: Sequence[str | Path]) -> list[RecordedTrial]:
    """One trial per CSV file, ids 0, 1, ... in the given order."""
    out: list[RecordedTrial] = []
    for trial_id, path in enumerate(paths):
        recording = read_csv_recording(path)
        bad = first_non_increasing(recording.stamps_ns)
        if bad is not None:
            line = int(recording.line_numbers[bad])
            previous = int(recording.line_numbers[bad - 1])
            raise RecordingError(
                f"{recording.path}:{line}: timestamp is not after line {previous}'s "
                f"(timestamps must rise within a trial)")
        out.append(RecordedTrial(trial_id, recording.label, recording.int16_frames(),
                                 recording.stamps_ns))
    return out


@dataclass(frozen=True)
class BagOptions:
    """How a recording is laid out in the bag (see the module doc)."""

    finger: str
    storage: str = "sqlite3"
    labels: bool = True
    clock: bool = False
    gap_s: float = DEFAULT_GAP_S
    start_ns: int | None = None
    """Bag time of the first frame; None: the first trial's recorded time."""

    def __post_init__(self) -> None:
        finger_index(self.finger)
        if self.storage not in STORAGES:
            raise BagError(f"storage must be one of {', '.join(STORAGES)}, got {self.storage!r}")
        if not MIN_GAP_S <= self.gap_s <= MAX_GAP_S:
            raise BagError(f"gap between trials must be in [{MIN_GAP_S:g}, {MAX_GAP_S:g}] s, "
                           f"got {self.gap_s:g}")
        if self.start_ns is not None and not 0 < self.start_ns <= _MAX_STAMP_NS:
            raise BagError(f"start must be a positive POSIX time before 2038, "
                           f"got {self.start_ns / _NS:g} s")


def bag_stamps(
    trials: Sequence[RecordedTrial], start_ns: int | None, gap_s: float
) -> list[npt.NDArray[np.int64]]:
    """Every trial's frame stamps in the bag: its recorded timing, trial after trial."""
    if not trials:
        return []
    slot = int(trials[0].stamps_ns[0]) if start_ns is None else start_ns
    gap_ns = round(gap_s * _NS)
    out: list[npt.NDArray[np.int64]] = []
    for trial in trials:
        stamps = trial.stamps_ns - trial.stamps_ns[0] + slot
        out.append(stamps)
        slot = int(stamps[-1]) + gap_ns
    return out


@dataclass(frozen=True)
class ConversionSummary:
    """What a conversion wrote."""

    path: Path
    trials: int
    frames: int
    first_ns: int
    last_ns: int
    counts: dict[str, int]


def _trial_event(store: Typestore, trial: RecordedTrial, phase: int, stamp_ns: int,
                 options: BagOptions) -> bytes:
    msg = exploration_trial_message(
        store, trial_id=trial.trial_id, phase=phase, stamp_ns=stamp_ns, frame_id=FRAME_ID,
        object_name=trial.label if options.labels else "",
        sliding_fingers=(options.finger,), holding_fingers=())
    return bytes(store.serialize_cdr(msg, EXPLORATION_TRIAL))


def _messages(store: Typestore, trials: Sequence[RecordedTrial],
              stamps: Sequence[npt.NDArray[np.int64]],
              options: BagOptions) -> Iterator[tuple[int, str, bytes]]:
    """(log time, topic, CDR bytes) of the tactile stream and the trial events, in time order."""
    slot = finger_index(options.finger)
    for trial, trial_stamps in zip(trials, stamps, strict=True):
        first, last = int(trial_stamps[0]), int(trial_stamps[-1])
        yield (first - EVENT_MARGIN_NS, TRIAL_TOPIC,
               _trial_event(store, trial, _PHASE_START, first, options))
        hand = np.zeros((trial.frames.shape[0], N_FINGERS, N_COLUMNS), dtype=np.int16)
        hand[:, slot] = trial.frames
        for stamp, frame in zip(trial_stamps.tolist(), hand, strict=True):
            yield stamp, TACTILE_TOPIC, biotac_all_to_cdr(stamp, frame, FRAME_ID)
        yield (last + EVENT_MARGIN_NS, TRIAL_TOPIC,
               _trial_event(store, trial, _PHASE_END, last, options))


def _clock(store: Typestore, first_ns: int, last_ns: int) -> Iterator[tuple[int, str, bytes]]:
    clock_cls, time_cls = store.types[CLOCK], store.types["builtin_interfaces/msg/Time"]
    for stamp in range(first_ns, last_ns + CLOCK_PERIOD_NS, CLOCK_PERIOD_NS):
        stamp = min(stamp, last_ns)
        sec, nanosec = divmod(stamp, _NS)
        msg = clock_cls(clock=time_cls(sec=sec, nanosec=nanosec))
        yield stamp, CLOCK_TOPIC, bytes(store.serialize_cdr(msg, CLOCK))


def _check_output(path: Path) -> None:
    if os.path.lexists(path):
        raise BagError(f"{path} already exists; choose a new bag path (nothing is overwritten)")
    if not path.parent.is_dir():
        raise BagError(f"{path}: {path.parent} is not an existing directory")


def write_recording_bag(
    path: str | Path,
    trials: Sequence[RecordedTrial],
    options: BagOptions,
    typestore: Typestore | None = None,
) -> ConversionSummary:
    """Write the trials as a new bag at ``path`` (laid out as the module doc says)."""
    path = Path(path)
    _check_output(path)
    if not trials:
        raise RecordingError("no trial to convert")
    stamps = bag_stamps(trials, options.start_ns, options.gap_s)
    first_ns = int(stamps[0][0]) - EVENT_MARGIN_NS
    last_ns = int(stamps[-1][-1]) + EVENT_MARGIN_NS
    if first_ns < 0 or last_ns > _MAX_STAMP_NS:
        raise RecordingError(
            f"the bag would span {first_ns / _NS:.3f}..{last_ns / _NS:.3f} s; stamps must lie "
            f"in (0, 2**31) s: pass --start")
    store = typestore or tactile_typestore()
    topics = {TACTILE_TOPIC: TopicSpec(BIOTAC_ALL, sensor=True),
              TRIAL_TOPIC: TopicSpec(EXPLORATION_TRIAL, sensor=False)}
    streams = [_messages(store, trials, stamps, options)]
    if options.clock:
        topics[CLOCK_TOPIC] = TopicSpec(CLOCK, sensor=False)
        streams.append(_clock(store, first_ns, last_ns))
    try:
        staging = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".partial",
                                        dir=path.parent))
    except OSError as exc:
        raise BagError(f"cannot write a bag in {path.parent}: {exc.strerror}") from None
    try:
        with BagRecorder(staging / path.name, topics, options.storage, typestore=store,
                         flush_period_s=60.0) as recorder:
            for stamp, topic, data in heapq.merge(*streams, key=lambda m: m[0]):
                recorder.write(topic, stamp, data)
            counts = dict(recorder.counts)
        _check_output(path)
        os.rename(staging / path.name, path)
        staging.rmdir()
        fsync_dir(path.parent)
    except OSError as exc:
        shutil.rmtree(staging, ignore_errors=True)
        raise BagError(f"cannot write bag {path}: {exc}") from None
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return ConversionSummary(path, len(trials), sum(len(s) for s in stamps),
                             first_ns, last_ns, counts)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="recording_to_bag",
        description="Write a BioTac recording (the real dataset's npz, or CSV files of its "
                    "layout) as a rosbag2 bag: /rh/tactile, /exploration/trial, /clock.",
        epilog="Exit status: 0 written, 1 bad input (the message names the file and line or "
               "trial; nothing is written), 2 bad usage.")
    parser.add_argument("inputs", type=Path, nargs="+", metavar="RECORDING",
                        help="one .npz dataset, or one or more .csv files (one trial each)")
    parser.add_argument("-o", "--output", type=Path, required=True,
                        help="the new bag directory (must not exist)")
    parser.add_argument("--finger", required=True, choices=FINGERS,
                        help="tactile slot of the recorded BioTac")
    parser.add_argument("--materials", help="npz only: material indices, e.g. 1,3-5")
    parser.add_argument("--trials", help="npz only: trial numbers within a material, e.g. 1-5")
    parser.add_argument("--storage", choices=STORAGES, default="sqlite3")
    parser.add_argument("--no-labels", action="store_true",
                        help="empty object_name on the trial events")
    parser.add_argument("--clock", action="store_true", help="also write /clock (every 10 ms)")
    parser.add_argument("--gap", type=float, default=DEFAULT_GAP_S, metavar="SECONDS",
                        help=f"time without frames between trials (default {DEFAULT_GAP_S:g})")
    parser.add_argument("--start", metavar="POSIX_SECONDS",
                        help="bag time of the first frame (default: its recorded time)")
    return parser


def _load(args: argparse.Namespace) -> list[RecordedTrial]:
    suffixes = {p.suffix.lower() for p in args.inputs}
    if suffixes == {".npz"} and len(args.inputs) == 1:
        materials = None if args.materials is None else parse_numbers(
            args.materials, "--materials")
        numbers = None if args.trials is None else parse_numbers(args.trials, "--trials")
        return npz_trials(args.inputs[0], materials, numbers)
    if suffixes == {".csv"}:
        if args.materials is not None or args.trials is not None:
            raise RecordingError("--materials and --trials select trials of an npz dataset; "
                                 "for CSV files, name the files to convert")
        return csv_trials(args.inputs)
    raise RecordingError(
        f"give one .npz dataset or one or more .csv files, got "
        f"{', '.join(str(p) for p in args.inputs)}")


def main(argv: Sequence[str] | None = None) -> int:
    """Command line; returns the exit status (see the parser's epilog)."""
    args = _parser().parse_args(argv)
    try:
        start_ns = None if args.start is None else parse_stamp_ns(args.start)
    except ValueError:
        print(f"recording_to_bag: --start: {args.start!r} is not a number of seconds",
              file=sys.stderr)
        return 2
    try:
        options = BagOptions(args.finger, args.storage, labels=not args.no_labels,
                             clock=args.clock, gap_s=args.gap, start_ns=start_ns)
        _check_output(args.output)
        trials = _load(args)
        summary = write_recording_bag(args.output, trials, options)
    except (RecordingError, BagError) as exc:
        print(f"recording_to_bag: {exc}", file=sys.stderr)
        return 1
    span = (summary.last_ns - summary.first_ns) / _NS
    print(f"recording_to_bag: wrote {summary.trials} trials ({summary.frames} frames, "
          f"{span:.1f} s of bag time, finger {options.finger}) to {summary.path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
