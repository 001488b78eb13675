"""QoS profiles by role, declared once (docs/design/architecture.md, "Topics and services").

- :data:`SENSOR`: camera topics (best effort, keep last 5: rclpy's sensor-data profile);
- :data:`RELIABLE`: commands and states (reliable, keep last 10);
- :data:`LATCHED`: latched state such as the episode status and case-base statistics (reliable,
  transient local, depth 1: a late joiner gets the last message);
- :data:`LATCHED_SUB`: the subscriber side of a latched topic whose consecutive messages all
  matter (an ENDED quickly followed by the next RUNNING): depth 10, compatible with LATCHED;
- :data:`CLOCK`: ``/clock`` (reliable, keep last 10, as rclpy's TimeSource subscribes).
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data

SENSOR: QoSProfile = qos_profile_sensor_data
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)
LATCHED_SUB = QoSProfile(
    depth=10, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)
CLOCK = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
