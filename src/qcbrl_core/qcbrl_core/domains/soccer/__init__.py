"""Robot-soccer domain (Half Field Offense): rules, features and parameters.

Importing this package registers the MuJoCo HFO environments ``hfo-1v0``, ``hfo-1v1`` and
``hfo-1v2`` in :mod:`qcbrl_core.envs` by string entry point (the simulator is imported only by
``qcbrl_core.envs.make``).
"""

from qcbrl_core.envs import register

#: The HFO scenarios (offense 1 against 0, 1 or 2 defenders): the names the simulator's
#: scenario table (qcbrl_sim.scenarios) defines and the referee accepts.
HFO_SCENARIOS = ("1v0", "1v1", "1v2")

for _scenario in HFO_SCENARIOS:
    register(
        f"hfo-{_scenario}",
        "qcbrl_sim.hfo_env:HfoEnv",
        override=True,
        scenario=_scenario,
    )
