"""QoS of the tactile stream, shared by its publisher and every subscriber of the graph."""

from rclpy.qos import QoSProfile, qos_profile_sensor_data

SENSOR_STREAM_QOS = QoSProfile(
    history=qos_profile_sensor_data.history,
    depth=1000,
    reliability=qos_profile_sensor_data.reliability,
    durability=qos_profile_sensor_data.durability,
)
"""Sensor-data QoS (best effort, volatile, keep last) with a deeper queue than its 5:
a simulator faster than real time, or a replayed bag, delivers frames in bursts, and a
burst longer than the queue is dropped. Best effort still matches any subscriber."""
