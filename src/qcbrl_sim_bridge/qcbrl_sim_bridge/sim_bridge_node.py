"""sim_bridge_node: the MuJoCo soccer world on ROS 2 (a thin node over :mod:`.bridge`).

Publishes ``/clock`` (the simulation owns time), ``camera/image_raw`` (rgb8),
``camera/camera_info`` and ``camera/pose`` (the head camera's optical frame in
``attacker/base_footprint``, what a robot gets from IMU + joint encoders; sensor-data QoS, one
stamp for the three) at ``camera_rate_hz`` and at every decision point, ``camera/preview``
(:mod:`qcbrl_ros.preview`: the frame shrunk, at most 10 per wall second, only while subscribed),
``sim/world_state`` (ground truth, reliable 10) and ``sim/decision_point`` (reliable 10); in
lockstep an unanswered decision point is published again with its frame and world state every
``decision_resend_s`` wall seconds, ``decision_resends`` times, then counts as DRIBBLE.
Subscribes ``reasoner/action`` and ``referee/episode`` (transient local, depth 1); serves
``sim/reset``. The simulation runs in its own thread (the bridge's), so the node works with any
executor; everything it publishes is published from that thread. ``main`` spins a
SingleThreadedExecutor (rclpy's MultiThreadedExecutor busy-loops with rmw_fastrtps while a
callback waits for a pool thread: qcbrl_bringup.system.InProcessNodes); a ``sim/reset`` then
holds the node's subscriptions until the simulation thread has reset, which needs none of
them. Parameters: :class:`.bridge.BridgeConfig`, read-only, defaults from
qcbrl_sim_bridge/data/sim_bridge.yaml
when the repository's copy exists.
"""

from __future__ import annotations

import os
import sys

os.environ.setdefault("MUJOCO_GL", "egl")

from dataclasses import asdict  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402
from geometry_msgs.msg import PoseStamped  # noqa: E402
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import CameraInfo, Image  # noqa: E402

from qcbrl_interfaces.msg import (  # noqa: E402
    DecisionPoint,
    EpisodeStatus,
    HighLevelAction,
    WorldState,
)
from qcbrl_interfaces.srv import ResetWorld  # noqa: E402
from qcbrl_ros import names, qos  # noqa: E402
from qcbrl_ros.node import run_node  # noqa: E402
from qcbrl_ros.preview import PreviewPublisher  # noqa: E402
from qcbrl_sim.camera import CameraIntrinsics  # noqa: E402
from qcbrl_sim_bridge import adapter  # noqa: E402
from qcbrl_sim_bridge.bridge import (  # noqa: E402
    DEFAULT_CONFIG_FILE,
    NODE_NAME,
    SCHEMA,
    BridgeConfig,
    DecisionPointInfo,
    LogRateLimiter,
    SimBridge,
    WorldSnapshot,
)


def default_config() -> BridgeConfig:
    """qcbrl_sim_bridge/data/sim_bridge.yaml of the repository when present, else the built-in
    defaults."""
    return BridgeConfig.from_yaml() if DEFAULT_CONFIG_FILE.is_file() else BridgeConfig()


class SimBridgeNode(Node):
    """The sim bridge node; ``defaults`` are the parameters' defaults (YAML, else built-in)."""

    def __init__(self, defaults: BridgeConfig | None = None, **node_kwargs: Any) -> None:
        super().__init__(NODE_NAME, **node_kwargs)
        defaults = defaults or default_config()
        schema = SCHEMA.with_defaults(asdict(defaults))
        self.config = BridgeConfig.from_mapping(schema.declare(self))
        self._limit = LogRateLimiter(2.0)
        self._clock_pub = self.create_publisher(Clock, names.CLOCK, qos.CLOCK)
        self._image_pub = self.create_publisher(Image, names.CAMERA_IMAGE, qos.SENSOR)
        self._info_pub = self.create_publisher(CameraInfo, names.CAMERA_INFO, qos.SENSOR)
        self._pose_pub = self.create_publisher(PoseStamped, names.CAMERA_POSE, qos.SENSOR)
        self._preview = PreviewPublisher(self)
        self._world_pub = self.create_publisher(WorldState, names.WORLD_STATE, qos.RELIABLE)
        self._decision_pub = self.create_publisher(
            DecisionPoint, names.DECISION_POINT, qos.RELIABLE
        )
        self.create_subscription(HighLevelAction, names.ACTION, self._on_action, qos.RELIABLE)
        self.create_subscription(EpisodeStatus, names.EPISODE, self._on_episode, qos.LATCHED)
        # The reset blocks until the simulation thread has done it: its own callback group, so
        # that a multi-threaded executor could keep serving the topics meanwhile.
        self.create_service(
            ResetWorld,
            names.RESET,
            self._on_reset,
            callback_group=MutuallyExclusiveCallbackGroup(),
        )
        self.bridge = SimBridge(self.config, sink=self)
        self.bridge.start()
        c = self.config
        self.get_logger().info(
            f"sim bridge up: {c.mode} mode, {c.fidelity} fidelity, scenario {c.scenario}, "
            f"camera {c.camera_width}x{c.camera_height} at {c.camera_rate_hz} Hz"
            + ("" if c.camera_enabled else " (disabled)")
        )

    # -- subscriptions and service ---------------------------------------------------------------
    def _on_action(self, msg: HighLevelAction) -> None:
        episode_id, decision_id, action = adapter.action_fields(msg)
        verdict = self.bridge.submit_action(episode_id, decision_id, action)
        if verdict.accepted:
            self.get_logger().debug(f"action accepted: {verdict.message}")
        elif verdict.kind == "duplicate":  # an answer to a re-sent decision point: harmless
            self.get_logger().debug(verdict.message)
        else:
            self.on_log("warn", verdict.kind, verdict.message)

    def _on_episode(self, msg: EpisodeStatus) -> None:
        self.bridge.set_episode(int(msg.episode_id), msg.state == EpisodeStatus.STATE_RUNNING)

    def _on_reset(self, request: ResetWorld.Request, response: ResetWorld.Response):
        response.success, response.message = self.bridge.request_reset(
            request.scenario, int(request.seed)
        )
        if not response.success:
            self.get_logger().warning(f"sim/reset refused: {response.message}")
        return response

    # -- BridgeSink (called from the simulation thread) -----------------------------------------
    def on_clock(self, stamp: float) -> None:
        """Publish /clock."""
        if self.context.ok():
            self._clock_pub.publish(adapter.clock_msg(stamp))

    def on_world_state(self, snapshot: WorldSnapshot) -> None:
        """Publish sim/world_state."""
        if self.context.ok():
            self._world_pub.publish(adapter.world_state_msg(snapshot))

    def on_camera_pose(self, stamp: float, pose: Any) -> None:
        """Publish camera/pose: the head camera in the attacker's base frame, the frame's stamp."""
        if self.context.ok():
            self._pose_pub.publish(adapter.camera_pose_msg(pose, stamp))

    def on_camera_frame(
        self, stamp: float, image: np.ndarray, intrinsics: CameraIntrinsics
    ) -> None:
        """Publish camera/camera_info and camera/image_raw with the same stamp, then
        camera/preview when it is due."""
        if self.context.ok():
            self._info_pub.publish(adapter.camera_info_msg(intrinsics, stamp))
            frame = adapter.image_msg(image, stamp)
            self._image_pub.publish(frame)
            self._preview.publish(image, frame.header)

    def on_decision_point(self, point: DecisionPointInfo) -> None:
        """Publish sim/decision_point."""
        if self.context.ok():
            self._decision_pub.publish(adapter.decision_point_msg(point))

    def on_episode_end(self, episode_id: int, outcome: str, info: dict[str, Any]) -> None:
        """Nothing to publish: the bridge has logged the end; the referee judges and announces it
        from sim/world_state."""

    def on_log(self, level: str, key: str, message: str) -> None:
        """Log ``message``; repetitive warnings (same ``key``) at most every 2 s."""
        if not self.context.ok():
            return
        logger = self.get_logger()
        if level in ("warn", "error"):
            dropped = self._limit(key)
            if dropped is None:
                return
            if dropped:
                message += f" ({dropped} similar messages suppressed)"
        # One call site per severity: rclpy keys its logging contexts by caller.
        if level == "debug":
            logger.debug(message)
        elif level == "info":
            logger.info(message)
        elif level == "warn":
            logger.warning(message)
        else:
            logger.error(message)

    def destroy_node(self) -> None:
        """Stop the simulation thread, then destroy the node."""
        self.bridge.stop()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """Run the sim bridge node (:func:`qcbrl_ros.node.run_node`)."""
    return run_node(SimBridgeNode, NODE_NAME, args)


if __name__ == "__main__":
    sys.exit(main())
