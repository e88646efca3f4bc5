"""Trials of rosbag2 bags holding BiotacAll frames and ExplorationTrial events.

The bag is read by tactile_bags' reader (the project's one; it refuses a missing, foreign or
unfinished bag saying what to do), and its messages go in log-time order through the same
message conversions and TrialAssembler the live node uses, so a recorded trial gives the
same window (and descriptor) offline as it did live. No ROS installation is needed: the
message types come from tactile_typestore().
"""

from __future__ import annotations

from pathlib import Path
from typing import Final

from rosbags.typesys.store import Typestore
from tactile_bags.bags import BagError, bag_topics, read_bag
from tactile_common.errors import MessageTypesError
from tactile_common.typestore import BIOTAC_ALL, EXPLORATION_TRIAL, tactile_typestore

from tactile_common import topics
from texture_features.assembler import AssemblerConfig, AssemblerStats, TrialAssembler
from texture_features.errors import SourceFormatError, TextureFeaturesError
from texture_features.messages import event_from_exploration_trial, frame_from_biotac_all_cdr
from texture_features.trial import TrialWindow

TACTILE_TOPIC: Final[str] = topics.TACTILE
TRIAL_TOPIC: Final[str] = topics.TRIAL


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
    try:
        store = typestore if typestore is not None else tactile_typestore(msg_dir)
    except MessageTypesError as exc:
        raise SourceFormatError(str(exc)) from None
    assembler = TrialAssembler(assembler_config, source=str(path))
    trials: list[TrialWindow] = []
    try:
        types = bag_topics(path)
        for topic, msgtype in ((tactile_topic, BIOTAC_ALL), (trial_topic, EXPLORATION_TRIAL)):
            if topic not in types:
                raise SourceFormatError(
                    f"{path}: no topic {topic} in bag (topics: {', '.join(sorted(types))})"
                )
            if types[topic] != msgtype:
                raise SourceFormatError(
                    f"{path}: topic {topic} has type {types[topic]}, expected {msgtype}"
                )
        counts = {tactile_topic: 0, trial_topic: 0}
        for message in read_bag(path, (tactile_topic, trial_topic)):
            index = counts[message.topic]
            counts[message.topic] += 1
            where = f"{path}: {message.topic} message {index} (log time {message.stamp_ns} ns)"
            try:
                if message.topic == tactile_topic:
                    trials += assembler.add_frame(*frame_from_biotac_all_cdr(
                        message.data, lambda raw: store.deserialize_cdr(raw, BIOTAC_ALL)))
                else:
                    msg = store.deserialize_cdr(message.data, EXPLORATION_TRIAL)
                    trials += assembler.add_event(event_from_exploration_trial(msg))
            except TextureFeaturesError as exc:
                raise SourceFormatError(f"{where}: {exc}") from None
            except (ValueError, TypeError, IndexError, AssertionError) as exc:
                raise SourceFormatError(
                    f"{where} cannot be decoded as {message.msgtype}: {exc}") from None
    except BagError as exc:
        raise SourceFormatError(f"{path}: not a readable rosbag2 bag ({exc})") from None
    trials += assembler.flush()
    if not trials:
        raise SourceFormatError(
            f"{path}: no complete trial (start and end events) on {trial_topic}"
        )
    return trials, assembler.stats
