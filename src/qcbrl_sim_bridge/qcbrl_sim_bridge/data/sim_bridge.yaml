# sim_bridge_node parameters (ROS 2 parameters file; the same names as qcbrl_sim_bridge.bridge.BridgeConfig).
# `--ros-args --params-file src/qcbrl_sim_bridge/qcbrl_sim_bridge/data/sim_bridge.yaml`; the node also takes its defaults from this file.
sim_bridge_node:
  ros__parameters:
    mode: lockstep            # lockstep: wait at each decision point for the matching action; realtime: never wait
    fidelity: humanoid        # humanoid (OP3 robots, head camera) | fast (planar players, follow camera)
    scenario: 1v2             # world built at start-up; sim/reset changes it (1v0 | 1v1 | 1v2)
    seed: 0                   # seed of the start-up layout
    real_time_factor: 1.0     # realtime mode: simulated s per wall s [0.01, 100]
    camera_rate_hz: 10.0      # frames per simulated s [0, 60]; decision points always get a frame
    world_state_rate_hz: 20.0 # sim/world_state per simulated s [0.1, 200] (plus one at every control-period end of play, with the rules' facts)
    camera_width: 426         # px [16, 1280]; 426 x 240 = the OP3 head camera (Logitech C920) at 16:9, 70 deg wide
    camera_height: 240        # px [16, 960]
    camera_enabled: true      # render and publish the attacker's camera
    hfo_params_file: ""       # HFO parameters YAML; empty: src/qcbrl_sim/qcbrl_sim/data/hfo.yaml
    reset_timeout_s: 120.0    # sim/reset waits this long (wall s) for the simulation thread [1, 600]
    decision_resend_s: 1.0    # lockstep: wall s without the action before the decision point (+ frame, world state) is sent again [0.05, 600]
    decision_resends: 3       # lockstep: re-sends before the decision counts as DRIBBLE (logged as an error) [0, 1000]
