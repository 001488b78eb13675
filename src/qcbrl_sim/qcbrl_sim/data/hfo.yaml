# Half Field Offense (HFO) in MuJoCo: physics, skill and rule parameters (SI units, radians).
# Loaded by qcbrl_core.domains.soccer.params.load_hfo_params; every key is optional (defaults in code).
physics:
  timestep: 0.025         # s; semi-implicit Euler, velocity servos with kv dt / m = 1 (deadbeat)
  control_period: 0.2     # s; behaviours, rules and the attacker's decisions run at 5 Hz
                          # (interceptions and goals are checked analytically along the ball
                          # path of each period); 0.1 s was tried, see docs/results/hfo.md
ball:
  radius: 0.07            # m; FIFA size-1 ball as in the KidSize rules (~0.14 m diameter)
  mass: 0.15              # kg
  rolling_friction: 0.002 # m; free ball (humanoid fidelity): decelerates ~0.2 m/s^2, a full
                          # OP3 kick (~1 m/s) rolls ~2.7 m (0.01 stopped it after ~0.5 m)
  drag: 0.6               # 1/s; planar ball (fast fidelity): speed decays as exp(-0.6 t)
player:
  radius: 0.12            # m; fast fidelity: a cylinder as wide as a KidSize robot
  height: 0.5             # m
  speed: 0.8              # m/s top speed of the attacker
  turn_rate: 4.0          # rad/s
  kickable_distance: 0.32 # m between player and ball centres: the player controls the ball
offense:
  dribble_power: 0.75     # m/s ball speed of a dribble touch: the ball stays 0.23-0.3 m ahead
                          # of the attacker running after it (0.7 and 0.8 tried, see the docs)
  dribble_time: 0.2       # s: the agent decides again no sooner than this after a kick (one
                          # control period: it decides at every period while it can kick)
  approach_distance: 0.22 # m: MOVE comes up behind the ball (as seen from the goal) to this
                          # distance between centres, within reach, without running into it
  dribble_dodge: 0.6      # rad turned away from an opponent closer than dodge_distance
  dodge_distance: 1.5     # m
  shot_power: 2.6         # m/s ball speed of a shot: with drag 0.6 it rolls 4.3 m, as HFO's
                          # strongest kick (3 m/cycle, decay 0.94) carries ~95 % of its half
                          # field: a far shot arrives slow and can be caught
  shot_noise_angle: 0.18  # rad std of the shot direction: far shots miss more; calibrated (was
                          # 0.35) so that RL scores 0.979 in 1v0 (docs/results/hfo.md)
  shot_noise_power: 0.10  # relative std of the shot speed
goalkeeper:
  speed: 0.07             # m/s; calibrated so that RL scores 0.783 in 1v1 (docs/results/hfo.md)
  catch_distance: 0.25    # m between keeper and ball centres: the keeper catches
  guard_distance: 0.6     # m from the goal centre along the ball line
  rush_distance: 1.2      # m: the keeper leaves the line for a ball this close to it
defender:
  speed: 0.56             # m/s; calibrated so that RL scores 0.406 in 1v2 (docs/results/hfo.md)
  tackle_distance: 0.30   # m between defender and ball centres: the defender takes the ball
  mark_distance: 1.5      # m: it marks the goal, this far in front of the ball on the ball-goal
                          # line (in the shooting lane; 0 = it only chases the ball)...
  mark_goal_distance: 1.0 # m: ...never nearer the goal centre than this...
  engage_distance: 0.8    # m: ...and goes for the ball once it is this close
rules:
  untouched_limit: 8.0    # s without the attacker touching the ball -> OUT_OF_TIME
  episode_limit: 40.0     # s -> OUT_OF_TIME
  near_miss_margin: 0.5   # m outside a post, or short of the line, counts as a near miss
start:
  ball_x: [0.3, 1.2]      # m: near the half-way line, as HFO
  ball_y: [-2.0, 2.0]     # m: random lateral position
  offense_behind: 0.4     # m: the attacker starts this far behind the ball
  keeper_jitter: 0.3      # m around the goal centre
  defender_x: [2.0, 3.6]  # m
  defender_y: [-1.5, 1.5] # m
