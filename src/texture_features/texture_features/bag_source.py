"""Reader for rosbag2 bags holding BiotacAll frames and ExplorationTrial events.

Messages are replayed in log-time order through the same message conversions
and TrialAssembler the live node uses, so a recorded trial gives the same
window (and descriptor) offline as it did live. No ROS installation is needed:
the message types come from tactile_typestore().
"""

from __future__ import annotations

from pathlib import Path
from typing import Final

from rosbags.rosbag2 import Reader, ReaderError
from rosbags.typesys.store import Typestore

from texture_features.assembler import AssemblerConfig, AssemblerStats, TrialAssembler
from texture_features.errors import SourceFormatError, TextureFeaturesError
from texture_features.messages import event_from_exploration_trial, frame_from_biotac_all
from texture_features.trial import TrialWindow
from texture_features.typestore import BIOTAC_ALL, EXPLORATION_TRIAL, tactile_typestore

TACTILE_TOPIC: Final[str] = "/rh/tactile"
TRIAL_TOPIC: Final[str] = "/exploration/trial"


def read_bag_trials(
    path: str | Path,
    *,
    msg_dir: str | Path | None = None,
    typestore: Typestore | None = None,
    assembler_config: AssemblerConfig | None = None,
    tactile_topic: str = TACTILE_TOPIC,
    trial_topic: str = TRIAL_TOPIC,
) -> tuple[list[TrialWindow], AssemblerStats]:
    """Every ended trial in the bag (in end order) and the assembler's counters.

    Errors (not a bag, topic missing or of the wrong type, malformed message,
    no trial at all) raise SourceFormatError naming the bag, topic and message.
    """
    path = Path(path)
    if not path.exists():
        raise SourceFormatError(f"{path}: no such bag")
    store = typestore if typestore is not None else tactile_typestore(msg_dir)
    assembler = TrialAssembler(assembler_config, source=str(path))
    trials: list[TrialWindow] = []
    try:
        with Reader(path) as reader:
            conns = {c.topic: c for c in reader.connections}
            for topic, msgtype in ((tactile_topic, BIOTAC_ALL), (trial_topic, EXPLORATION_TRIAL)):
                if topic not in conns:
                    raise SourceFormatError(
                        f"{path}: no topic {topic} in bag (topics: {', '.join(sorted(conns))})"
                    )
                if conns[topic].msgtype != msgtype:
                    raise SourceFormatError(
                        f"{path}: topic {topic} has type {conns[topic].msgtype}, expected {msgtype}"
                    )
            wanted = [conns[tactile_topic], conns[trial_topic]]
            counts = {tactile_topic: 0, trial_topic: 0}
            for conn, log_ns, raw in reader.messages(connections=wanted):
                index = counts[conn.topic]
                counts[conn.topic] += 1
                try:
                    msg = store.deserialize_cdr(raw, conn.msgtype)
                    if conn.topic == tactile_topic:
                        stamp, frame = frame_from_biotac_all(msg)
                        trials += assembler.add_frame(stamp, frame)
                    else:
                        trials += assembler.add_event(event_from_exploration_trial(msg))
                except TextureFeaturesError as exc:
                    raise SourceFormatError(
                        f"{path}: {conn.topic} message {index} (log time {log_ns} ns): {exc}"
                    ) from None
                except (ValueError, TypeError, IndexError, AssertionError) as exc:
                    raise SourceFormatError(
                        f"{path}: {conn.topic} message {index} (log time {log_ns} ns) cannot "
                        f"be decoded as {conn.msgtype}: {exc}"
                    ) from None
    except (ReaderError, FileNotFoundError) as exc:
        raise SourceFormatError(f"{path}: not a readable rosbag2 bag ({exc})") from None
    trials += assembler.flush()
    if not trials:
        raise SourceFormatError(
            f"{path}: no complete trial (start and end events) on {trial_topic}"
        )
    return trials, assembler.stats
