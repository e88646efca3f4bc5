"""rosbag2 bags of the tactile graph, written and read with the pure-Python rosbags library.

Messages are stored as the CDR bytes the middleware delivered (the recorder subscribes raw),
so a bag holds exactly what was on the wire; message definitions and offered QoS profiles
go into the bag's metadata so ``ros2 bag play`` on a full Jazzy install and other rosbag2
readers open it. sqlite3 is the default storage, MCAP an option.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Final, Literal

from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import Reader, ReaderError, StoragePlugin, Writer, WriterError
from rosbags.typesys.store import Typestore
from texture_features.typestore import tactile_typestore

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


SENSOR_QOS: Final[Qos] = _qos(QosReliability.BEST_EFFORT, 5)
"""rclpy's qos_profile_sensor_data, as stored in a bag."""
EVENT_QOS: Final[Qos] = _qos(QosReliability.RELIABLE, 100)


@dataclass(frozen=True)
class TopicSpec:
    """A recorded topic: its message type and whether it is a best-effort sensor stream."""

    msgtype: str
    sensor: bool


GRAPH_TOPICS: Final[Mapping[str, TopicSpec]] = {
    "/rh/tactile": TopicSpec("tactile_interfaces/msg/BiotacAll", sensor=True),
    "/joint_states": TopicSpec("sensor_msgs/msg/JointState", sensor=True),
    "/exploration/trial": TopicSpec("tactile_interfaces/msg/ExplorationTrial", sensor=False),
    "/texture_features/descriptors": TopicSpec(
        "tactile_interfaces/msg/TextureDescriptor", sensor=False),
    "/transfer_learner/recognition": TopicSpec(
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


class BagRecorder:
    """Writes raw messages into a new rosbag2 bag; use as a context manager."""

    def __init__(
        self,
        path: str | Path,
        topics: Mapping[str, TopicSpec] = GRAPH_TOPICS,
        storage: str = "sqlite3",
        typestore: Typestore | None = None,
    ) -> None:
        if storage not in STORAGES:
            raise BagError(f"storage must be one of {STORAGES}, got {storage!r}")
        if not topics:
            raise BagError("no topics to record")
        self.path = Path(path)
        if self.path.exists():
            raise BagError(f"{self.path} already exists; rosbag2 bags are never overwritten")
        store = typestore or tactile_typestore()
        unknown = sorted(s.msgtype for s in topics.values() if s.msgtype not in store.fielddefs)
        if unknown:
            raise BagError(f"unknown message types: {', '.join(unknown)}")
        self._writer = Writer(self.path, version=9, storage_plugin=_PLUGINS[storage])
        try:
            self._writer.open()
        except (WriterError, OSError) as exc:
            raise BagError(f"cannot create bag {self.path}: {exc}") from exc
        self._connections = {
            topic: self._writer.add_connection(
                topic, spec.msgtype, typestore=store,
                offered_qos_profiles=[SENSOR_QOS if spec.sensor else EVENT_QOS])
            for topic, spec in topics.items()
        }
        self.counts: dict[str, int] = dict.fromkeys(topics, 0)
        self._open = True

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

    def close(self) -> None:
        """Finish the bag (writes metadata.yaml); idempotent."""
        if self._open:
            self._open = False
            self._writer.close()


def read_bag(path: str | Path, topics: Iterable[str] | None = None) -> Iterator[BagMessage]:
    """Messages of a bag in time order, optionally of some topics only.

    Raises BagError with the bag's path for a missing, corrupt or foreign bag.
    """
    bag = Path(path)
    if not bag.exists():
        raise BagError(f"bag {bag} does not exist")
    wanted = None if topics is None else set(topics)
    try:
        with Reader(bag) as reader:
            connections = [c for c in reader.connections if wanted is None or c.topic in wanted]
            missing = sorted((wanted or set()) - {c.topic for c in reader.connections})
            if missing:
                raise BagError(f"bag {bag} has no topic(s) {', '.join(missing)}")
            for connection, stamp, data in reader.messages(connections=connections):
                yield BagMessage(connection.topic, connection.msgtype, int(stamp), bytes(data))
    except BagError:
        raise
    except ReaderError as exc:
        raise BagError(f"cannot read bag {bag}: {exc}") from exc
    except (OSError, KeyError, ValueError) as exc:
        raise BagError(f"cannot read bag {bag}: {type(exc).__name__}: {exc}") from exc


def bag_topics(path: str | Path) -> dict[str, str]:
    """Topic → message type of a bag."""
    bag = Path(path)
    try:
        with Reader(bag) as reader:
            return {c.topic: c.msgtype for c in reader.connections}
    except ReaderError as exc:
        raise BagError(f"cannot read bag {bag}: {exc}") from exc


def replay_offsets(stamps_ns: Iterable[int], rate: float) -> list[float]:
    """Wall-clock seconds after the start at which each message is due, at a speed factor."""
    if not rate > 0:
        raise BagError(f"rate must be positive, got {rate}")
    stamps = list(stamps_ns)
    if not stamps:
        return []
    t0 = stamps[0]
    return [(s - t0) / 1e9 / rate for s in stamps]
