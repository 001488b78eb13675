"""Topic and service names of the system, declared once (docs/design/architecture.md).

Names are relative (resolved in the node's namespace) except ``/clock``. Nodes, the system
orchestrator, benches and tests use these constants instead of string literals, so that a
renamed topic is renamed everywhere.
"""

from __future__ import annotations

# -- topics ---------------------------------------------------------------------------------------
CLOCK = "/clock"
CAMERA_IMAGE = "camera/image_raw"
CAMERA_INFO = "camera/camera_info"
CAMERA_POSE = "camera/pose"
#: A small, rate-limited copy of camera/image_raw for viewers, while subscribed (qcbrl_ros.preview).
CAMERA_PREVIEW = "camera/preview"
WORLD_STATE = "sim/world_state"
DECISION_POINT = "sim/decision_point"
DETECTIONS = "perception/detections"
PERCEPTION_STATE = "perception/state"
ACTION = "reasoner/action"
EPISODE = "referee/episode"
CASE_BASE = "reasoner/case_base"
EXPLANATION = "reasoner/explanation"

# -- services -------------------------------------------------------------------------------------
RESET = "sim/reset"
RUN_EPISODES = "referee/run_episodes"
SAVE_CASE_BASE = "reasoner/save_case_base"

# -- node names (= the executables) ---------------------------------------------------------------
SIM_BRIDGE_NODE = "sim_bridge_node"
PERCEPTION_NODE = "perception_node"
REASONER_NODE = "reasoner_node"
REFEREE_NODE = "referee_node"
