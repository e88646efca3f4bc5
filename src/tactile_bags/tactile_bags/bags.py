"""rosbag2 bags of the tactile graph, written and read with the pure-Python rosbags library.

Messages are stored as the CDR bytes the middleware delivered (the recorder subscribes raw),
so a bag holds exactly what was on the wire; message definitions and offered QoS profiles
go into the bag's metadata so ``ros2 bag play`` on a full Jazzy install and other rosbag2
readers open it. sqlite3 is the default storage, MCAP an option.

A recording is made durable as it goes, so a killed recorder loses at most the last
``flush_period_s``: sqlite3 is written in WAL mode (rosbag2's "resilient" preset:
``journal_mode=WAL``, ``synchronous=NORMAL``) and committed every period, MCAP writes a
chunk every period. metadata.yaml is written at close only, as rosbag2 does; after a kill,
``bag_reindex`` (tactile_bags.repair) rebuilds it from the storage file.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType, TracebackType
from typing import Final, Literal

import apsw
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import (
    CompressionMode,
    Reader,
    ReaderError,
    StoragePlugin,
    Writer,
    WriterError,
)
from rosbags.rosbag2.storage_mcap import McapWriter
from rosbags.rosbag2.storage_sqlite3 import Sqlite3Writer
from rosbags.typesys.store import Typestore
from tactile_common.topics import DESCRIPTORS, JOINT_STATES, RECOGNITION, TACTILE, TRIAL
from tactile_common.typestore import tactile_typestore

Storage = Literal["sqlite3", "mcap"]
STORAGES: Final[tuple[str, ...]] = ("sqlite3", "mcap")
_PLUGINS: Final[dict[str, StoragePlugin]] = {
    "sqlite3": StoragePlugin.SQLITE3,
    "mcap": StoragePlugin.MCAP,
}


class BagError(ValueError):
    """A bag cannot be written or read; the message names the bag and the problem."""


_INFINITE = QosTime(sec=2147483647, nsec=4294967295)


def _qos(reliability: QosReliability, depth: int) -> Qos:
    return Qos(
        history=QosHistory.KEEP_LAST,
        depth=depth,
        reliability=reliability,
        durability=QosDurability.VOLATILE,
        deadline=_INFINITE,
        lifespan=_INFINITE,
        liveliness=QosLiveliness.AUTOMATIC,
        liveliness_lease_duration=_INFINITE,
        avoid_ros_namespace_conventions=False,
    )


OFFERED_SENSOR_QOS: Final[Qos] = _qos(QosReliability.BEST_EFFORT, 5)
"""What a bag's metadata records as offered for a sensor stream: rclpy's
qos_profile_sensor_data (the live profiles are tactile_common.qos)."""
OFFERED_EVENT_QOS: Final[Qos] = _qos(QosReliability.RELIABLE, 100)
"""What a bag's metadata records as offered for events and results (tactile_common.qos's
EVENT_QOS, in rosbags' terms)."""


@dataclass(frozen=True)
class TopicSpec:
    """A recorded topic: its message type and whether it is a best-effort sensor stream."""

    msgtype: str
    sensor: bool


GRAPH_TOPICS: Final[Mapping[str, TopicSpec]] = {
    TACTILE: TopicSpec("tactile_interfaces/msg/BiotacAll", sensor=True),
    JOINT_STATES: TopicSpec("sensor_msgs/msg/JointState", sensor=True),
    TRIAL: TopicSpec("tactile_interfaces/msg/ExplorationTrial", sensor=False),
    DESCRIPTORS: TopicSpec(
        "tactile_interfaces/msg/TextureDescriptor", sensor=False),
    RECOGNITION: TopicSpec(
        "tactile_interfaces/msg/TextureRecognition", sensor=False),
}
"""What the graph records by default: the tactile stream, joints, trials, results."""


@dataclass(frozen=True)
class BagMessage:
    """One stored message: topic, type, receive time (ns) and its CDR bytes."""

    topic: str
    msgtype: str
    stamp_ns: int
    data: bytes


class _DurableSqlite3Writer(Sqlite3Writer):
    """rosbags' sqlite3 storage in WAL mode, committed on flush instead of only at close.

    rosbags commits once, at close, so a kill lost the whole recording. Here every flush
    commits; a kill loses only the open transaction, and SQLite's own recovery (which
    bag_reindex runs) keeps every committed one. At close the log is folded back
    (journal_mode=DELETE), so a finished bag is one .db3 file, as before.
    """

    def __init__(self, path: Path, compression: CompressionMode) -> None:
        super().__init__(path, compression)
        self.conn.execute("PRAGMA journal_mode=WAL")
        self.conn.execute("PRAGMA synchronous=NORMAL")

    def flush(self) -> None:
        """Commit what was written so far."""
        self.conn.commit()

    def close(self, version: int, metadata: str) -> None:
        self.conn.commit()
        self.conn.execute("PRAGMA journal_mode=DELETE")
        super().close(version, metadata)


class _DurableMcapWriter(McapWriter):
    """rosbags' MCAP storage, writing its pending chunk to the file on flush.

    rosbags closes a chunk at 1 MiB and keeps it in memory until then; a flush writes it
    (schema and channel records before any message go out as top-level records) and flushes
    the file, so a file cut by a kill holds every flushed chunk intact.
    """

    def flush(self) -> None:
        """Write the pending chunk (if any) and flush the file."""
        if self.chunk.msgs:
            self.close_chunk()
        elif self.chunk.bio.tell():
            self.bio.write(self.chunk.bio.getvalue())
            self.chunk.bio.seek(0)
            self.chunk.bio.truncate()
        self.bio.flush()


class _DurableWriter(Writer):
    """rosbags' Writer with the durable storages above."""

    STORAGE_PLUGINS = MappingProxyType({
        StoragePlugin.SQLITE3: _DurableSqlite3Writer,
        StoragePlugin.MCAP: _DurableMcapWriter,
    })

    def flush(self) -> None:
        """Make everything written so far survive a kill of this process."""
        storage = self.storage
        if isinstance(storage, (_DurableSqlite3Writer, _DurableMcapWriter)):
            storage.flush()


DEFAULT_FLUSH_PERIOD_S: Final[float] = 0.5
"""How much of a recording a kill may cost at most (plus what was still in transit)."""


class BagRecorder:
    """Writes raw messages into a new rosbag2 bag; use as a context manager.

    What is written is flushed to the storage file at least every ``flush_period_s`` (on
    the next write, or by calling :meth:`flush_if_due` from a timer), so a kill loses at
    most that much; metadata.yaml is written by :meth:`close`.
    """

    def __init__(
        self,
        path: str | Path,
        topics: Mapping[str, TopicSpec] = GRAPH_TOPICS,
        storage: str = "sqlite3",
        typestore: Typestore | None = None,
        flush_period_s: float = DEFAULT_FLUSH_PERIOD_S,
    ) -> None:
        if storage not in STORAGES:
            raise BagError(f"storage must be one of {STORAGES}, got {storage!r}")
        if not topics:
            raise BagError("no topics to record")
        if not 0.0 < flush_period_s <= 60.0:
            raise BagError(f"flush period must be in (0, 60] s, got {flush_period_s}")
        self.path = Path(path)
        if self.path.exists():
            raise BagError(f"{self.path} already exists; rosbag2 bags are never overwritten")
        store = typestore or tactile_typestore()
        unknown = sorted(s.msgtype for s in topics.values() if s.msgtype not in store.fielddefs)
        if unknown:
            raise BagError(f"unknown message types: {', '.join(unknown)}")
        self.flush_period_s = flush_period_s
        self._writer = _DurableWriter(self.path, version=9, storage_plugin=_PLUGINS[storage])
        try:
            self._writer.open()
        except (WriterError, OSError, apsw.Error) as exc:
            raise BagError(f"cannot create bag {self.path}: {exc}") from exc
        self._connections = {
            topic: self._writer.add_connection(
                topic, spec.msgtype, typestore=store,
                offered_qos_profiles=[OFFERED_SENSOR_QOS if spec.sensor else OFFERED_EVENT_QOS])
            for topic, spec in topics.items()
        }
        self.counts: dict[str, int] = dict.fromkeys(topics, 0)
        self._open = True
        self._flushed_at = time.monotonic()
        self.flush()  # the topics are on disk before the first message

    def __enter__(self) -> BagRecorder:
        return self

    def __exit__(
        self, _t: type[BaseException] | None, _e: BaseException | None, _tb: TracebackType | None
    ) -> None:
        self.close()

    def write(self, topic: str, stamp_ns: int, data: bytes) -> None:
        """Store one message's CDR bytes under its receive time."""
        if not self._open:
            raise BagError(f"bag {self.path} is closed")
        connection = self._connections.get(topic)
        if connection is None:
            raise BagError(f"topic {topic!r} is not recorded in {self.path}")
        self._writer.write(connection, int(stamp_ns), data)
        self.counts[topic] += 1
        self.flush_if_due()

    def flush(self) -> None:
        """Make every message written so far survive a kill of this process."""
        if self._open:
            self._writer.flush()
            self._flushed_at = time.monotonic()

    def flush_if_due(self) -> None:
        """Flush if the last flush is ``flush_period_s`` ago (cheap; call it often)."""
        if time.monotonic() - self._flushed_at >= self.flush_period_s:
            self.flush()

    def close(self) -> None:
        """Finish the bag (writes metadata.yaml); idempotent."""
        if self._open:
            self._open = False
            self._writer.close()


STORAGE_SUFFIXES: Final[dict[str, str]] = {"sqlite3": ".db3", "mcap": ".mcap"}


def storage_files(bag: Path) -> dict[str, list[Path]]:
    """The storage files of a bag directory, by storage (sorted; empty lists left out)."""
    found = {name: sorted(p for p in bag.glob(f"*{suffix}") if not p.is_dir())
             for name, suffix in STORAGE_SUFFIXES.items()}
    return {name: files for name, files in found.items() if files}


def _check_bag(bag: Path) -> None:
    """Refuse, with what to do, a path that is no readable bag before rosbags opens it."""
    if not bag.exists():
        raise BagError(f"bag {bag} does not exist")
    if not bag.is_dir():
        if bag.suffix in STORAGE_SUFFIXES.values() and bag.is_file():
            return  # a bare storage file: rosbags reads it without metadata.yaml
        raise BagError(f"{bag} is not a rosbag2 bag (expected a bag directory)")
    files = storage_files(bag)
    for path in (p for paths in files.values() for p in paths):
        if not path.is_file():
            raise BagError(f"bag {bag}: {path.name} is not a regular file")
    if not (bag / "metadata.yaml").exists():
        if files:
            raise BagError(
                f"bag {bag} has no metadata.yaml (its recorder was probably killed); "
                f"run `bag_reindex {bag}` to rebuild it from the storage file")
        raise BagError(f"{bag} is not a rosbag2 bag (no metadata.yaml, no .db3 or .mcap file)")
    for db in files.get("sqlite3", []):
        for leftover in (Path(f"{db}-wal"), Path(f"{db}-journal")):
            if leftover.exists() and leftover.stat().st_size > 0:
                raise BagError(
                    f"bag {bag} was not closed cleanly ({leftover.name} is left over); "
                    f"run `bag_reindex --force {bag}` to recover it")


@contextmanager
def _reader(bag: Path) -> Iterator[Reader]:
    """An open rosbags Reader; every way a bag can fail to read becomes a BagError."""
    _check_bag(bag)
    hint = f"; if its recorder was killed, run `bag_reindex --force {bag}`"
    try:
        with Reader(bag) as reader:
            yield reader
    except BagError:
        raise
    except ReaderError as exc:
        raise BagError(f"cannot read bag {bag}: {exc}{hint}") from exc
    except (OSError, KeyError, ValueError, EOFError, apsw.Error) as exc:
        raise BagError(f"cannot read bag {bag}: {type(exc).__name__}: {exc}{hint}") from exc


def read_bag(path: str | Path, topics: Iterable[str] | None = None) -> Iterator[BagMessage]:
    """Messages of a bag in time order, optionally of some topics only.

    Raises BagError with the bag's path for a missing, corrupt, unfinished or foreign bag,
    saying what to do (e.g. run bag_reindex for the bag of a killed recorder).
    """
    bag = Path(path)
    wanted = None if topics is None else set(topics)
    with _reader(bag) as reader:
        connections = [c for c in reader.connections if wanted is None or c.topic in wanted]
        missing = sorted((wanted or set()) - {c.topic for c in reader.connections})
        if missing:
            raise BagError(f"bag {bag} has no topic(s) {', '.join(missing)}")
        for connection, stamp, data in reader.messages(connections=connections):
            yield BagMessage(connection.topic, connection.msgtype, int(stamp), bytes(data))


def bag_topics(path: str | Path) -> dict[str, str]:
    """Topic → message type of a bag."""
    with _reader(Path(path)) as reader:
        return {c.topic: c.msgtype for c in reader.connections}


DEFAULT_CLOCK_HZ: Final[float] = 40.0
"""/clock rate of a replay, as rosbag2's player (``ros2 bag play --clock`` defaults to 40)."""
MAX_CLOCK_HZ: Final[float] = 1000.0


class ClockPacer:
    """Decides when a replay publishes /clock: at most ``hz`` times a second of wall time,
    and never ahead of the bag time already played.

    One /clock per message (400 Hz for the 100 Hz tactile stream at rate 4) made every
    sim-time node spend most of a core on clock callbacks. A time is offered after each
    message is published (its stamp) and while waiting for the next one (the bag time so
    far, which is before that message's stamp), so a sim-time node never sees a time whose
    messages have not been sent: windows cut by its timer hold the same frames as live.
    """

    def __init__(self, publish: Callable[[int], None], hz: float = DEFAULT_CLOCK_HZ) -> None:
        if not 0.0 < hz <= MAX_CLOCK_HZ:
            raise BagError(f"/clock rate must be in (0, {MAX_CLOCK_HZ:g}] Hz, got {hz}")
        self._publish = publish
        self.period_s = 1.0 / hz
        self.next_due_s = float("-inf")
        self.last_ns: int | None = None
        self.published = 0

    def offer(self, now_s: float, stamp_ns: int) -> None:
        """Publish ``stamp_ns`` (never less than the last time published) if one is due."""
        if now_s >= self.next_due_s:
            self.publish(stamp_ns)
            self.next_due_s = now_s + self.period_s

    def publish(self, stamp_ns: int) -> None:
        """Publish now, regardless of the rate (e.g. the bag's last time at its end)."""
        stamp = int(stamp_ns) if self.last_ns is None else max(self.last_ns, int(stamp_ns))
        self._publish(stamp)
        self.last_ns = stamp
        self.published += 1


def replay_offsets(stamps_ns: Iterable[int], rate: float) -> list[float]:
    """Wall-clock seconds after the start at which each message is due, at a speed factor."""
    if not rate > 0:
        raise BagError(f"rate must be positive, got {rate}")
    stamps = list(stamps_ns)
    if not stamps:
        return []
    t0 = stamps[0]
    return [(s - t0) / 1e9 / rate for s in stamps]
