"""Message classes and QoS profiles for bag topics (the rclpy side of tactile_bags.bags)."""

from __future__ import annotations

import importlib
from typing import Any

from rclpy.qos import QoSProfile
from tactile_common.qos import EVENT_QOS, SENSOR_STREAM_QOS

from tactile_bags.bags import BagError, TopicSpec


def message_class(msgtype: str) -> Any:
    """The generated Python class of a rosbag2 type name such as ``sensor_msgs/msg/JointState``."""
    parts = msgtype.split("/")
    if len(parts) != 3 or parts[1] != "msg":
        raise BagError(f"not a message type name: {msgtype!r}")
    try:
        return getattr(importlib.import_module(f"{parts[0]}.msg"), parts[2])
    except (ImportError, AttributeError) as exc:
        raise BagError(f"message type {msgtype} is not installed: {exc}") from exc


def qos_for(spec: TopicSpec) -> QoSProfile:
    """Sensor streams are best effort (qos_profile_sensor_data); events are reliable."""
    if spec.sensor:
        return SENSOR_STREAM_QOS
    return EVENT_QOS
