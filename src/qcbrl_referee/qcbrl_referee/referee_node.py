"""referee_node: runs episodes and judges them (a thin node around
:class:`~qcbrl_referee.referee_core.RefereeCore`).

Serves ``referee/run_episodes`` (RunEpisodes: scenario, count, seed). For each episode it resets
the world through ``sim/reset``, publishes ``referee/episode`` RUNNING (latched), judges the
episode from the rules' facts of the period-end ``sim/world_state`` messages (``period_end``),
counts ``sim/decision_point``, publishes ENDED with the outcome and near miss, and starts the
next one (contracts.md, "The closed loop"). A steady-clock watchdog
ends an episode whose sim time stops moving on (no world state, or only repeats of the last) and
says which message stopped: it also follows ``reasoner/action``, so it can tell a sim waiting for
an action from a sim gone quiet. Parameters: qcbrl_referee/data/referee.yaml.

Faults (docs/results/reliability.md): ``sim/reset`` is sent once the service is found and sent again
every ``reset_resend`` s until it is answered (a request to a sim that died, or whose service is
not matched yet, is lost), for at most ``reset_timeout`` s. An episode whose sim restarted under
it (its clock went back) is voided: ENDED with outcome NONE and the reason in the log; its seed
is played again. With ``state_file`` set, a restarted referee numbers episodes on after the last
id it handed out (contracts.md, "Episode ids") and voids the episode it left RUNNING.

Run alone: ``referee_node --ros-args --params-file qcbrl_referee/data/referee.yaml`` (the
executable is in
``ros2_ws/install/qcbrl_referee/lib/qcbrl_referee/``).
"""

from __future__ import annotations

import sys
import time
from typing import Any

from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node

from qcbrl_core.domains.soccer import HFO_SCENARIOS
from qcbrl_core.domains.soccer.rules import Outcome
from qcbrl_interfaces.msg import DecisionPoint, EpisodeStatus, HighLevelAction, WorldState
from qcbrl_interfaces.srv import ResetWorld, RunEpisodes
from qcbrl_referee.adapter import snapshot_from_msg, status_msg
from qcbrl_referee.referee_core import (
    EndReason,
    EpisodeStart,
    EpisodeState,
    RefereeConfig,
    RefereeCore,
    StatusData,
)
from qcbrl_referee.referee_state import (
    RefereeState,
    RefereeStateError,
    read_state,
    resume_point,
    write_state,
)
from qcbrl_ros import names, qos
from qcbrl_ros.node import run_node
from qcbrl_ros.params import Param, Schema

_C = RefereeConfig()
#: The referee's parameters (qcbrl_referee/data/referee.yaml).
SCHEMA = Schema(
    names.REFEREE_NODE,
    (
        Param(
            "untouched_limit",
            _C.untouched_limit,
            "sim s without an attacker touch -> OUT_OF_TIME",
            0.1,
            1e4,
        ),
        Param("episode_limit", _C.episode_limit, "sim s of an episode -> OUT_OF_TIME", 0.1, 1e5),
        Param(
            "near_miss_margin",
            _C.near_miss_margin,
            "m outside a post / short of the line",
            0.0,
            5.0,
        ),
        Param(
            "shot_speed",
            _C.shot_speed,
            "ball speed [m/s] from the attacker that is a shot",
            0.1,
            50.0,
        ),
        Param(
            "world_state_timeout",
            _C.world_state_timeout,
            "wall s without sim-time progress (no newer world state) before the watchdog ends "
            "the episode",
            0.1,
            1e4,
        ),
        Param(
            "reset_timeout",
            _C.reset_timeout,
            "wall s to wait for sim/reset (all attempts) before the run is aborted",
            0.1,
            1e4,
        ),
        Param(
            "reset_resend",
            _C.reset_resend,
            "wall s to wait for one sim/reset answer before the request is sent again",
            0.1,
            1e4,
        ),
        Param("first_episode_id", 1, "id of the first episode (see state_file)", 1, 2**31 - 1),
        Param(
            "state_file",
            "",
            "JSON file of the last episode id: a restarted referee numbers on after it; "
            "empty: none",
        ),
        Param("watchdog_period", 0.2, "wall s between watchdog checks", 0.01, 10.0),
    ),
)
_RULES = (
    "untouched_limit",
    "episode_limit",
    "near_miss_margin",
    "shot_speed",
    "world_state_timeout",
    "reset_timeout",
    "reset_resend",
)


class RefereeNode(Node):
    """The referee node (see the module docstring).

    Keyword arguments go to :class:`rclpy.node.Node` (``context``, ``parameter_overrides``...).
    """

    def __init__(self, node_name: str = names.REFEREE_NODE, **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        p = SCHEMA.declare(self)
        self.config = RefereeConfig(**{k: p[k] for k in _RULES})
        self.state_file = str(p["state_file"])
        first_id, interrupted = self._resume(int(p["first_episode_id"]))
        self.core = RefereeCore(self.config, time.monotonic, first_id, scenarios=HFO_SCENARIOS)
        self._pending: EpisodeStart | None = None
        self._in_flight: Any = None  # the future of the sim/reset request in flight
        self._sent_at = 0.0
        self._attempts = 0
        self._waiting_said = False
        self.status_pub = self.create_publisher(EpisodeStatus, names.EPISODE, qos.LATCHED)
        self.reset_client = self.create_client(ResetWorld, names.RESET)
        self.create_subscription(WorldState, names.WORLD_STATE, self._on_world, qos.RELIABLE)
        self.create_subscription(
            DecisionPoint, names.DECISION_POINT, self._on_decision, qos.RELIABLE
        )
        self.create_subscription(HighLevelAction, names.ACTION, self._on_action, qos.RELIABLE)
        self.create_service(RunEpisodes, names.RUN_EPISODES, self._on_run)
        self.create_timer(
            float(p["watchdog_period"]), self._tick, clock=Clock(clock_type=ClockType.STEADY_TIME)
        )
        if interrupted is None:
            self._publish(self.core.status())
        else:
            reason = (
                f"void: the referee restarted while episode {interrupted} was RUNNING: episode "
                f"{interrupted} is voided (not judged, nothing to learn)"
            )
            self.get_logger().warning(reason)
            self._publish(
                StatusData(
                    interrupted,
                    EpisodeState.ENDED,
                    Outcome.NONE,
                    reason=reason,
                    end_reason=EndReason.VOID,
                )
            )
            self._save_state(interrupted, "ENDED")
        self.get_logger().info(
            "referee ready: call referee/run_episodes (scenario, count, seed); next episode id "
            f"{first_id}"
        )

    # -- state file ---------------------------------------------------------------------------
    def _resume(self, first_episode_id: int) -> tuple[int, int | None]:
        if not self.state_file:
            return first_episode_id, None
        try:
            state = read_state(self.state_file)
        except RefereeStateError as exc:
            self.get_logger().error(
                f"{exc}; numbering episodes from first_episode_id = {first_episode_id}"
            )
            return first_episode_id, None
        first_id, interrupted = resume_point(state, first_episode_id)
        if state is not None:
            self.get_logger().info(
                f"state file {self.state_file}: last episode {state.episode_id} {state.state}; "
                f"numbering on from {first_id}"
            )
        return first_id, interrupted

    def _save_state(self, episode_id: int, state: str) -> None:
        if not self.state_file:
            return
        try:
            write_state(self.state_file, RefereeState(episode_id, state))
        except OSError as exc:
            self.get_logger().error(
                f"referee state file {self.state_file} not written ({exc}): a restarted referee "
                "may number episodes from an older id"
            )

    # -- publishing ---------------------------------------------------------------------------
    def _publish(self, status: Any, wait_acked: bool = False) -> None:
        self.status_pub.publish(status_msg(status, self.get_clock().now().to_msg()))
        if wait_acked:
            # Let every reader have the ENDED before the next RUNNING replaces it (depth 1).
            self.status_pub.wait_for_all_acked(Duration(seconds=1.0))

    # -- run ----------------------------------------------------------------------------------
    def _on_run(self, request: RunEpisodes.Request, response: RunEpisodes.Response) -> Any:
        response.accepted, response.message = self.core.request(
            request.scenario, int(request.episodes), int(request.seed)
        )
        if response.accepted:
            self.get_logger().info(f"run_episodes: {response.message}")
            self._start_next()
        else:
            self.get_logger().warning(f"run_episodes refused: {response.message}")
        return response

    def _start_next(self) -> None:
        start = self.core.next_episode()
        if start is None:
            done = self.core.results
            if done:
                self.get_logger().info(f"run finished: {len(done)} episodes judged so far")
            return
        self._pending = start
        self._send_reset()

    def _send_reset(self) -> None:
        """Send ``sim/reset`` for the pending episode once the service is discovered."""
        start = self._pending
        if start is None or self._in_flight is not None:
            return
        if not self.reset_client.service_is_ready():
            if not self._waiting_said:
                self._waiting_said = True
                self.get_logger().warning(
                    f"episode {start.episode_id}: waiting for the sim/reset service"
                )
            return
        self._waiting_said = False
        self._attempts += 1
        self._sent_at = time.monotonic()
        req = ResetWorld.Request(scenario=start.scenario, seed=start.seed)
        future = self.reset_client.call_async(req)
        self._in_flight = future
        future.add_done_callback(lambda f, s=start: self._on_reset(s, f))

    def _resend_reset(self) -> None:
        """Send ``sim/reset`` again when its answer has not come for ``reset_resend`` s."""
        future, start = self._in_flight, self._pending
        if future is None or start is None or future.done():
            return
        waited = time.monotonic() - self._sent_at
        if waited < self.config.reset_resend:
            return
        # The request may have gone to a sim that died (its DDS entity lingers until the lease
        # expires) or before the new sim's service matched: drop it and ask again.
        self.reset_client.remove_pending_request(future)
        self._in_flight = None
        self.get_logger().warning(
            f"episode {start.episode_id}: sim/reset not answered in {waited:.1f} s "
            f"(attempt {self._attempts}); sending it again"
        )
        self._send_reset()

    def _on_reset(self, start: EpisodeStart, future: Any) -> None:
        if self._in_flight is future:
            self._in_flight = None
        if self._pending is not start:
            return  # the run was aborted meanwhile, or another attempt was answered first
        self._pending = None
        attempts, self._attempts = self._attempts, 0
        try:
            result = future.result()
        except Exception as exc:  # noqa: BLE001  (a failed service call, reported)
            result = None
            message = f"sim/reset failed: {exc}"
        else:
            message = result.message if result is not None else "sim/reset gave no response"
        if result is None or not result.success:
            self.core.abort(message)
            self.get_logger().error(f"episode {start.episode_id}: {message}; run aborted")
            return
        status = self.core.started(start.episode_id)
        self._save_state(start.episode_id, "RUNNING")
        self._publish(status)
        tries = f" (sim/reset answered at attempt {attempts})" if attempts > 1 else ""
        self.get_logger().info(
            f"episode {start.episode_id} ({start.index + 1}/{start.count}) RUNNING: "
            f"{start.scenario}, seed {start.seed}{tries}"
        )

    # -- judging ------------------------------------------------------------------------------
    def _on_world(self, msg: WorldState) -> None:
        snap = snapshot_from_msg(msg)
        void, message = self.core.on_sim_restart(snap)
        if message:
            self.get_logger().warning(message)
        if void is not None:
            self._ended(void)
            return
        problem = snap.problem()
        if problem is not None and self.core.state == EpisodeState.RUNNING:
            self.get_logger().warning(f"{problem}; snapshot ignored")
            return
        status = self.core.on_world(snap)
        if status is not None:
            self._ended(status)

    def _on_decision(self, msg: DecisionPoint) -> None:
        warning = self.core.on_decision(int(msg.episode_id), int(msg.decision_id))
        if warning:
            self.get_logger().warning(warning)

    def _on_action(self, msg: HighLevelAction) -> None:
        self.core.on_action(int(msg.episode_id), int(msg.decision_id))

    def _ended(self, status: Any) -> None:
        if status.outcome == Outcome.NONE:
            self.get_logger().warning(f"episode {status.episode_id} ENDED void: {status.reason}")
        else:
            near = ", near miss" if status.near_miss else ""
            self.get_logger().info(
                f"episode {status.episode_id} ENDED {status.outcome.name}{near}: "
                f"{status.decisions} decisions, {status.duration:.1f} s"
                + (f" ({status.reason})" if status.reason else "")
            )
        self._save_state(status.episode_id, "ENDED")
        self._publish(status, wait_acked=True)
        self._start_next()

    def _tick(self) -> None:
        self._resend_reset()
        self._send_reset()
        status, message = self.core.check_watchdog()
        if message:
            self.get_logger().error(message)
        if status is not None:
            self._ended(status)
        elif message and not self.core.resetting:
            self._drop_reset()

    def _drop_reset(self) -> None:
        """The run was aborted: forget the pending reset and its request."""
        if self._in_flight is not None:
            self.reset_client.remove_pending_request(self._in_flight)
        self._pending, self._in_flight, self._attempts = None, None, 0


def main(args: list[str] | None = None) -> int:
    """Entry point of the ``referee_node`` executable (:func:`qcbrl_ros.node.run_node`)."""
    return run_node(RefereeNode, names.REFEREE_NODE, args)


if __name__ == "__main__":
    sys.exit(main())
