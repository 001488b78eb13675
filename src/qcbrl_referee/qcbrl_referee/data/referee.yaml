# referee_node parameters (ROS 2 parameters file): `--ros-args --params-file src/qcbrl_referee/qcbrl_referee/data/referee.yaml`.
# Every name is declared once in qcbrl_referee/referee_node.py (PARAMS: default, meaning, range).
# Limits as the HFO rules in src/qcbrl_sim/qcbrl_sim/data/hfo.yaml (rules section).
referee_node:
  ros__parameters:
    untouched_limit: 8.0        # sim s without the attacker touching the ball -> OUT_OF_TIME
    episode_limit: 40.0         # sim s of an episode -> OUT_OF_TIME
    near_miss_margin: 0.5       # m outside a post, or short of the line, is a near miss
    shot_speed: 2.0             # m/s: a ball leaving the attacker this fast is a shot (dribbles ~1 m/s)
    world_state_timeout: 10.0   # wall s without sim-time progress (no newer sim/world_state): the watchdog ends the episode OUT_OF_TIME
    reset_timeout: 120.0        # wall s to wait for sim/reset (all attempts) before the run is aborted
    reset_resend: 10.0          # wall s to wait for one sim/reset answer before sending it again
    first_episode_id: 1         # id of the first episode (see state_file)
    state_file: ""              # JSON file of the last episode id (qcbrl system sets one); "": none
    watchdog_period: 0.2        # wall s between watchdog checks
