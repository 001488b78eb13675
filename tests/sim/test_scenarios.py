"""The simulator's scenario table and the core's scenario names agree (the referee, which must
not import the simulator, accepts exactly the core's names)."""

import pytest

from qcbrl_core.domains.soccer import HFO_SCENARIOS
from qcbrl_sim.scenarios import SCENARIOS, get_scenario


def test_the_simulator_defines_exactly_the_core_scenarios():
    assert tuple(SCENARIOS) == HFO_SCENARIOS


def test_an_unknown_scenario_names_the_known_ones():
    with pytest.raises(ValueError, match="known: 1v0, 1v1, 1v2"):
        get_scenario("2v2")
