# reasoner_node parameters (ROS 2 parameters file): `--ros-args --params-file src/qcbrl_reasoner/qcbrl_reasoner/data/reasoner.yaml`.
# Every name is declared once in qcbrl_reasoner/reasoner_node.py (PARAMS: default, meaning, range).
# Values: the paper's HFO settings (section 5.1.2), the same as src/qcbrl_core/qcbrl_core/data/qcbrl.yaml's hfo section.
reasoner_node:
  ros__parameters:
    method: qcbrl               # qcbrl | qcbrl+ | qcbrwm | qrl | random-qcbrl | random
    case_base_path: ""          # SQLite case base; empty: in memory only (qcbrl system sets one)
    seed: 0                     # seed of the agent's generator [0, 2^31-1]
    epsilon: 0.10               # exploration rate of epsilon-greedy [0, 1]
    gamma: 0.95                 # discount factor [0, 1]
    alpha: 0.10                 # learning rate [0, 1]
    lam: 0.9375                 # eligibility-trace decay of SARSA(lambda) [0, 1]
    similarity_threshold: 0.9   # Retrieve needs Sim_Q >= this ("10%") [0, 1]
    removal_threshold: 0.7      # Retain removes cases whose trust is below this (tenths) [0, 1]
    problem_solver: sarsa_lambda  # sarsa_lambda | q_learning | random
    traces: accumulating        # accumulating | replacing
    reward_success: 100.0       # reward at a goal
    reward_failure: -500.0      # reward at any other episode end
    reward_step: -0.1           # reward of every action
    max_distance: 20.0          # SoccerStates with a larger distance are rejected [m]
    unobservable_action: 0      # goal out of view: DRIBBLE (0) or SHOOT (1), no case, no learning
    qcbrl_config: ""            # qcbrl.yaml with the EOPRA section; empty: src/qcbrl_core/qcbrl_core/data/qcbrl.yaml
