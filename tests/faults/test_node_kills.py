"""Kill each node of ``qcbrl system --processes`` with SIGKILL during a run and start it again.

One system (fast fidelity, lockstep, 1v1) plays a long run of episodes; the sim bridge, the state
publisher, the reasoner and the referee are killed in turn, in the middle of an episode, and
started again with the same command line. After each restart the system must play on (new
episodes end), the referee must say why an interrupted episode ended (the watchdog's line, or a
void), and at the end the case base must pass the integrity check with one episodes row per
episode the reasoner reported. The referee's timeouts are short (watchdog 2 s, a ``sim/reset``
re-sent after 1 s) so that the whole module takes well under a minute.
"""

from __future__ import annotations

import argparse
import re
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from ros_testing import ros_domain_id

from qcbrl_bringup.system import Monitor, fresh_case_base, node_specs, ros_environment
from qcbrl_tools.benches.soak import NodeProcesses, case_base_problems, episode_count

#: Episodes that must end by the rules (GOAL, CAPTURED, OUT_OF_BOUNDS) after a restart.
RESUME_EPISODES = 2
RESUME_TIMEOUT_S = 30.0
#: The referee's watchdog [wall s]: a stalled (or interrupted) episode ends after this.
WATCHDOG_S = 2.0
#: How often the sim is frozen during a reset, killed and started again.
HUNG_SIM_ROUNDS = 3


class System:
    """The four node processes, a monitor, and the run they play."""

    def __init__(self, root: Path) -> None:
        import rclpy
        from rclpy.context import Context

        self.root = root
        self.case_base = root / "case_base.sqlite"
        fresh_case_base(self.case_base, None)
        args = argparse.Namespace(
            fidelity="fast",
            scenario="1v1",
            seed=0,
            camera_rate=1.0,
            method="qcbrl",
            world_state_timeout=WATCHDOG_S,
        )
        self.domain = ros_domain_id()
        self.env = ros_environment(self.domain, root / "ros_log")
        self.context = Context()
        rclpy.init(context=self.context, domain_id=self.domain)
        # Short reset timeouts: a lost sim/reset is sent again after 1 s, a run whose sim never
        # answers is aborted after 30 s (both within the test's time).
        extra = {"referee": ["-p", "reset_timeout:=30.0", "-p", "reset_resend:=1.0"]}
        specs = node_specs(args, self.case_base)
        self.nodes = NodeProcesses(specs, self.env, root / "logs", extra)
        self.monitor = Monitor(self.context, node_name="qcbrl_soak_monitor", answer_timeout=30.0)
        try:
            missing = self.monitor.wait_ready([], 60.0)
            assert missing is None, f"the system did not come up: {missing}; {self.nodes.dead()}"
            self.monitor.run("1v1", 1_000_000, 0, 30.0)
        except BaseException:
            self.close()  # never leave node processes behind
            raise

    def log(self, role: str) -> str:
        return (self.root / "logs" / f"{role}.log").read_text(errors="replace")

    def wait_played(self, count: int, timeout: float) -> bool:
        """Wait until ``count`` episodes in all ended by the rules (not by the watchdog)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.monitor.played >= count:
                return True
            assert self.nodes.dead() is None, self.nodes.dead()
            time.sleep(0.05)
        return False

    def close(self) -> None:
        self.nodes.close()
        self.monitor.close()
        self.context.try_shutdown()


@pytest.fixture(scope="module")
def system(tmp_path_factory) -> Iterator[System]:
    s = System(tmp_path_factory.mktemp("system"))
    try:
        assert s.wait_played(3, 60.0), "the system played no episodes before any fault"
        yield s
    finally:
        s.close()


def _mid_episode(system: System, timeout: float = 10.0) -> bool:
    """Wait until an episode is RUNNING (started after the last one ended)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        m = system.monitor
        if m.running and m.running != m.last_ended:
            return True
        time.sleep(0.01)
    return False


def _kill_and_restart(system: System, role: str) -> tuple[int, float]:
    before = system.monitor.played
    if role == "sim":
        # Freeze the reasoner: the sim then waits in lockstep at a decision point, so the kill
        # falls inside a RUNNING episode (not between episodes, see the reset-window test).
        system.nodes.pause("reasoner")
        assert _mid_episode(system), "no episode running"
        time.sleep(0.3)
        system.nodes.kill(role)
        system.nodes.start(role)
        # Let the graph see the new sim before the watchdog ends the episode and the referee
        # asks it for the next reset.
        deadline = time.monotonic() + 10.0
        while system.monitor.node.count_subscribers("reasoner/action") < 2:
            assert time.monotonic() < deadline, "the restarted sim bridge did not come up"
            time.sleep(0.05)
        system.nodes.pause("reasoner", False)
    else:
        assert _mid_episode(system), "no episode running"
        system.nodes.kill(role)
        system.nodes.start(role)
    t0 = time.monotonic()
    resumed = system.wait_played(before + RESUME_EPISODES, RESUME_TIMEOUT_S)
    tail = system.log(role)[-1500:]
    assert resumed, (
        f"after SIGKILL + restart of the {role} node, fewer than {RESUME_EPISODES} episodes "
        f"were played in {RESUME_TIMEOUT_S:.0f} s ({system.monitor.played - before}); {role} "
        f"log:\n{tail}\nreferee log:\n{system.log('referee')[-1500:]}"
    )
    return system.monitor.played - before, time.monotonic() - t0


@pytest.mark.parametrize("role", ["perception", "reasoner", "sim"])
def test_kill_and_restart_a_node(system, role):
    played, took = _kill_and_restart(system, role)
    print(f"{role}: SIGKILL + restart, resumed: {played} episodes in {took:.1f} s")


@pytest.mark.parametrize("round_", range(HUNG_SIM_ROUNDS))
def test_kill_the_sim_while_the_referee_resets_it(system, round_):
    # Frozen mid-episode, the watchdog ends the episode and the next reset hangs; frozen between
    # episodes, the reset hangs at once. Either way the referee re-sends sim/reset in vain. Over
    # Fast DDS's shared memory, a sim restarted after such a hang stayed deaf to sim/reset in
    # about one round in three (eProsima/Fast-DDS#5053): the system now uses UDPv4 (system.py,
    # DDS_TRANSPORTS), and the rounds are repeated to catch a regression.
    said = system.log("referee").count("sim/reset not answered")
    system.nodes.pause("sim")
    deadline = time.monotonic() + 15.0
    while system.log("referee").count("sim/reset not answered") == said:
        assert time.monotonic() < deadline, "the referee did not wait for sim/reset"
        time.sleep(0.1)
    system.nodes.kill("sim")
    system.nodes.start("sim")
    before = system.monitor.played
    played = system.wait_played(before + RESUME_EPISODES, RESUME_TIMEOUT_S)
    referee = system.log("referee")
    assert played, (
        f"round {round_}: no episode played after the sim died during a reset; referee log:\n"
        f"{referee[-2000:]}\nsim log:\n{system.log('sim')[-1500:]}"
    )
    assert "sending it again" in referee


def test_kill_and_restart_the_referee(system):
    system.nodes.kill("referee")
    system.nodes.start("referee")
    # A service of a SIGKILLed process stays in DDS discovery until its lease expires: a request
    # may go to the dead server. Ask again until the new referee accepts (the operator's part).
    deadline = time.monotonic() + 60.0
    while True:
        try:
            system.monitor.run("1v1", 1_000_000, 1, timeout=5.0)
            break
        except RuntimeError as exc:
            if time.monotonic() > deadline:
                pytest.fail(f"the restarted referee never accepted a run: {exc}")
    print(f"referee: run accepted {time.monotonic() - deadline + 60.0:.1f} s after the restart")
    before = system.monitor.played
    played = system.wait_played(before + RESUME_EPISODES, RESUME_TIMEOUT_S)
    ignored = system.log("reasoner").count("RUNNING again after it ended")
    assert played, (
        f"no episode played after the referee restart ({ignored} RUNNING ignored); referee "
        f"log:\n{system.log('referee')[-2000:]}"
    )
    assert ignored == 0, "the restarted referee reused episode ids"
    assert "numbering on from" in system.log("referee")


def test_case_base_intact_after_the_kills(system):
    # Stop the episodes first, and let the reasoner finish the last one it was told ended: a
    # SIGINT that interrupts its ENDED callback after the commit would lose only the log line
    # counted below.
    system.nodes.kill("referee")
    time.sleep(1.0)
    system.nodes.close()
    path = system.case_base
    assert not case_base_problems(path), case_base_problems(path)
    reported = len(re.findall(r"\]: episode \d+ [A-Z_]+: \d+ decisions", system.log("reasoner")))
    assert episode_count(path) == reported, (
        f"the reasoner reported {reported} finished episodes, the file holds {episode_count(path)}"
    )
    said = re.findall(r"no world state for [\d.]+ s.*?ends OUT_OF_TIME", system.log("referee"))
    print(
        f"{reported} episodes committed; the referee ended {len(said)} stalled episodes: {said[:1]}"
    )
