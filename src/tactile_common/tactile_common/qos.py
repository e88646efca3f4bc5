"""QoS profiles of the graph's topics, shared by every publisher and subscriber."""

from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data

SENSOR_STREAM_QOS = QoSProfile(
    history=qos_profile_sensor_data.history,
    depth=1000,
    reliability=qos_profile_sensor_data.reliability,
    durability=qos_profile_sensor_data.durability,
)
"""Sensor-data QoS (best effort, volatile, keep last) with a deeper queue than its 5:
a simulator faster than real time, or a replayed bag, delivers frames in bursts, and a
burst longer than the queue is dropped. Best effort still matches any subscriber."""

EVENT_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
"""Trial events, descriptors and recognitions: reliable, since each one is a whole trial."""
