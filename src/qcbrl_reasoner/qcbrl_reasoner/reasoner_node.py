"""reasoner_node: a thin ROS 2 node around :class:`~qcbrl_reasoner.reasoner_core.Reasoner`.

Subscribes ``perception/state`` (SoccerState) and ``referee/episode`` (EpisodeStatus, latched);
publishes ``reasoner/action`` (HighLevelAction) at every decision point of the RUNNING episode and
``reasoner/case_base`` (CaseBaseStats, latched) after every episode (a decision point sent
again gets the same action again, decided once); serves
``reasoner/save_case_base`` (std_srvs/Trigger). Parameters: qcbrl_reasoner/data/reasoner.yaml.

A case base that cannot be committed (a full disk) is logged as an error and committed again at
the next episode end; the node keeps running with its case base in memory, and the file keeps the
last committed episode. An episode the referee voids (ENDED, outcome NONE) teaches nothing.

Run alone: ``reasoner_node --ros-args --params-file qcbrl_reasoner/data/reasoner.yaml`` (the
executable is in
``ros2_ws/install/qcbrl_reasoner/lib/qcbrl_reasoner/``; ``ros2 run qcbrl_reasoner reasoner_node``
on a ROS 2 install).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from rclpy.node import Node
from std_msgs.msg import String
from std_srvs.srv import Trigger

from qcbrl_core.agents import AgentParams
from qcbrl_core.config import ConfigError, Rewards, load_config
from qcbrl_interfaces.msg import CaseBaseStats, EpisodeStatus, HighLevelAction, SoccerState
from qcbrl_reasoner.adapter import action_msg, explanation, stats_msg
from qcbrl_reasoner.reasoner_core import (
    METHODS,
    ActionChoice,
    Reasoner,
    ReasonerConfig,
    ReasonerStartError,
)
from qcbrl_ros import names, qos
from qcbrl_ros.node import run_node
from qcbrl_ros.params import Param, ParamError, Schema
from qcbrl_ros.soccer_state import state_from_msg

_P = AgentParams()
_R = Rewards()

#: The reasoner's parameters (defaults: the paper's values, section 5.1.2).
SCHEMA = Schema(
    names.REASONER_NODE,
    (
        Param("method", "qcbrl", "agent: " + ", ".join(METHODS), choices=METHODS),
        Param("case_base_path", "", "SQLite case-base file; empty: in memory only"),
        Param("seed", 0, "seed of the agent's random generator", 0, 2**31 - 1),
        Param("epsilon", _P.epsilon, "exploration rate of epsilon-greedy", 0.0, 1.0),
        Param("gamma", _P.gamma, "discount factor", 0.0, 1.0),
        Param("alpha", _P.alpha, "learning rate", 0.0, 1.0),
        Param("lam", _P.lam, "eligibility-trace decay lambda of SARSA(lambda)", 0.0, 1.0),
        Param(
            "similarity_threshold",
            _P.similarity_threshold,
            "Retrieve needs Sim_Q >= this",
            0.0,
            1.0,
        ),
        Param(
            "removal_threshold",
            _P.removal_threshold,
            "Retain removes cases below this trust",
            0.0,
            1.0,
        ),
        Param(
            "problem_solver",
            _P.problem_solver,
            "problem solver of the CBR methods",
            choices=("sarsa_lambda", "q_learning", "random"),
        ),
        Param("traces", _P.traces, "eligibility traces", choices=("accumulating", "replacing")),
        Param("reward_success", _R.success, "reward at a goal", -1e6, 1e6),
        Param("reward_failure", _R.failure, "reward at any other episode end", -1e6, 1e6),
        Param("reward_step", _R.step, "reward of every action", -1e6, 1e6),
        Param("max_distance", 20.0, "largest plausible distance in a SoccerState [m]", 0.1, 1e3),
        Param(
            "unobservable_action",
            0,
            "action when the goal is out of view (0 DRIBBLE, 1 SHOOT); no case is made",
            0,
            1,
        ),
        Param("qcbrl_config", "", "qcbrl.yaml with the EOPRA section; empty: the repository's"),
    ),
)


def config_from_params(values: dict[str, Any]) -> ReasonerConfig:
    """The core's configuration from the declared parameter values.

    Raises:
        ParamError: An invalid combination (e.g. removal threshold not a tenth), named.
    """
    try:
        eopra = load_config(values["qcbrl_config"] or None).eopra
    except ConfigError as exc:
        raise ParamError("qcbrl_config", str(exc)) from None
    try:
        return _config(values, eopra)
    except ValueError as exc:  # a combination the agent or the core refuses
        raise ParamError(None, f"invalid parameters: {exc}") from None


def _config(values: dict[str, Any], eopra: Any) -> ReasonerConfig:
    agent = AgentParams(
        epsilon=values["epsilon"],
        gamma=values["gamma"],
        alpha=values["alpha"],
        lam=values["lam"],
        similarity_threshold=values["similarity_threshold"],
        removal_threshold=values["removal_threshold"],
        problem_solver=values["problem_solver"],
        traces=values["traces"],
    )
    rewards = Rewards(values["reward_success"], values["reward_failure"], values["reward_step"])
    return ReasonerConfig(
        method=values["method"],
        case_base_path=values["case_base_path"],
        seed=values["seed"],
        agent=agent,
        rewards=rewards,
        eopra=eopra,
        max_distance=values["max_distance"],
        unobservable_action=values["unobservable_action"],
    )


class ReasonerNode(Node):
    """The reasoner node (see the module docstring).

    Keyword arguments go to :class:`rclpy.node.Node` (``context``, ``parameter_overrides``...).

    Raises:
        ReasonerStartError: The case-base file is unusable (the node is destroyed again).
        ValueError: A parameter is invalid.
    """

    def __init__(self, node_name: str = names.REASONER_NODE, **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        try:
            self.config = config_from_params(SCHEMA.declare(self))
            self.core = Reasoner(self.config)
        except (ReasonerStartError, ValueError):
            self.destroy_node()
            raise
        self.last_choice: ActionChoice | None = None
        # A decision point of an episode whose RUNNING status has not arrived yet (the topics
        # are not ordered with each other): answered as soon as the status comes.
        self._early: SoccerState | None = None
        self.action_pub = self.create_publisher(HighLevelAction, names.ACTION, qos.RELIABLE)
        self.stats_pub = self.create_publisher(CaseBaseStats, names.CASE_BASE, qos.LATCHED)
        #: Each decision's problem, source and retrieved case (Sim_Q, trust), JSON.
        self.explain_pub = self.create_publisher(String, names.EXPLANATION, qos.RELIABLE)
        self.create_subscription(SoccerState, names.PERCEPTION_STATE, self._on_state, qos.RELIABLE)
        self.create_subscription(EpisodeStatus, names.EPISODE, self._on_episode, qos.LATCHED_SUB)
        self.create_service(Trigger, names.SAVE_CASE_BASE, self._on_save)
        self._publish_stats()
        path = self.config.case_base_path
        cb = str(Path(path).resolve()) if path else "memory"
        self.get_logger().info(
            f"reasoner {self.config.method}: case base {cb} with {self.core.case_base_size} cases "
            f"after {self.core.stored_episodes} stored episodes"
        )

    def _publish_stats(self) -> None:
        self.stats_pub.publish(stats_msg(self.core.stats, self.get_clock().now().to_msg()))

    def _on_state(self, msg: SoccerState) -> None:
        if msg.decision_id == 0:
            return  # perception publishes every frame; only decision points need an action
        last = self.last_choice
        if (
            last is not None
            and (msg.episode_id, msg.decision_id) == (last.episode_id, last.decision_id)
            and self.core.running_episode == last.episode_id
        ):
            # The decision point was sent again (its action may have been lost): the same
            # answer again, without deciding (and learning) twice.
            self.get_logger().debug(
                f"decision {msg.decision_id} of episode {msg.episode_id} again: action re-sent"
            )
            self.action_pub.publish(action_msg(last, msg.header))
            return
        result = self.core.decide(state_from_msg(msg))
        if not isinstance(result, ActionChoice):
            running = self.core.running_episode
            if (
                result.kind == "other_episode"
                and not self.core.has_ended(msg.episode_id)
                and (running is None or msg.episode_id > running)
            ):
                self._early = msg
                self.get_logger().info(
                    f"decision {msg.decision_id} of episode {msg.episode_id} held until the "
                    "referee's RUNNING status for it arrives"
                )
                return
            self.get_logger().warning(result.reason)
            return
        self.last_choice = result
        self.action_pub.publish(action_msg(result, msg.header))
        self.explain_pub.publish(
            String(data=json.dumps(explanation(result, self.core.config.eopra)))
        )

    def _on_episode(self, msg: EpisodeStatus) -> None:
        if msg.state == EpisodeStatus.STATE_RUNNING:
            warning = self.core.on_episode_running(int(msg.episode_id))
            if warning:
                self.get_logger().warning(warning)
            early, self._early = self._early, None
            if early is not None and early.episode_id == msg.episode_id:
                self._on_state(early)
        elif msg.state == EpisodeStatus.STATE_ENDED:
            result = self.core.on_episode_ended(int(msg.episode_id), int(msg.outcome))
            if hasattr(result, "reason"):
                if result.kind == "voided":
                    self.get_logger().warning(result.reason)
                else:
                    self.get_logger().info(result.reason)
                return
            self.get_logger().info(
                f"episode {result.episode_id} {result.outcome.name}: {result.decisions} decisions "
                f"({result.from_cases} from cases), +{result.created} -{result.removed} cases, "
                f"{result.cases} stored"
            )
            if result.commit_error:
                self.get_logger().error(
                    f"case base not saved ({self.core.unsaved_episodes} episodes pending): "
                    f"{result.commit_error}; keeping the last committed episode in the file and "
                    "the case base in memory, retrying at the next episode end"
                )
            elif result.recommitted:
                self.get_logger().info(
                    f"case base saved again: {result.recommitted} pending episodes committed "
                    f"with episode {result.episode_id}"
                )
            self._publish_stats()

    def _on_save(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        try:
            response.message = self.core.save()
            response.success = True
        except OSError as exc:
            response.success = False
            response.message = f"saving the case base failed: {exc}"
            self.get_logger().error(response.message)
        return response

    def destroy_node(self) -> None:
        """Close the case-base file (everything is committed already) and destroy the node."""
        core = getattr(self, "core", None)
        if core is not None:
            lost = core.close()
            if lost:
                self.get_logger().error(f"case base closed: {lost}")
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """Entry point of the ``reasoner_node`` executable (:func:`qcbrl_ros.node.run_node`)."""
    return run_node(ReasonerNode, names.REASONER_NODE, args, start_errors=(ReasonerStartError,))


if __name__ == "__main__":
    sys.exit(main())
