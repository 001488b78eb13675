# QCBRL parameters of the paper (Homem et al.), loaded by qcbrl_core.config.load_config.
# Distances in metres, angles in degrees counter-clockwise from the observer's front.
eopra:
  m: 6                     # distance granularity: 2m = 12 distance sectors -> 6 regions
  n: 6                     # orientation granularity: 4n = 24 sectors (lines every 30 deg) -> 8 regions
  elevation: 1.0           # scale of the observer's elevated point; distance boundaries x elevation
  distance_boundaries: [0.33, 0.66, 1.00, 1.50, 3.00]   # at | very close | close | far | very far | farthest
  orientation_edges_deg: [-30, 30, 60, 120, 150, 210, 240, 300]  # f lf l lb b rb r rf (section 5.1.1)

hfo:                       # section 5.1.2
  agent:
    epsilon: 0.10
    gamma: 0.95
    alpha: 0.10
    lam: 0.9375
    similarity_threshold: 0.9   # "10%": Sim_Q >= 0.9, within 10% of the maximum CND distance (0.1 selectable)
    removal_threshold: 0.7
    problem_solver: sarsa_lambda
    traces: accumulating
  rewards:
    success: 100.0
    failure: -500.0
    step: -0.1

gridworld:                 # sections 5.2.2 and 5.2.3 (standard gridworld and lava world)
  agent:
    epsilon: 0.10
    gamma: 0.9
    alpha: 0.10
    lam: 0.0                    # one-step Q-learning (Sutton and Barto's code) has no traces
    similarity_threshold: 0.9
    removal_threshold: 0.7
    problem_solver: q_learning
    traces: accumulating
  rewards:
    success: 100.0
    failure: -100.0
    step: 0.0
