# Ground truth of the simulated world (field frame: origin at the centre spot,
# +x towards the attacked goal, +y to the left; SI units, radians).

std_msgs/Header header              # simulation time stamp; frame_id "field"
geometry_msgs/Pose ball             # ball pose [m]
geometry_msgs/Twist ball_velocity   # ball velocity [m/s, rad/s] in the field frame
RobotState[] robots

# The HFO rules' facts at the end of a control period, as the sim's own rules see them
# (qcbrl_core.domains.soccer.rules.PlaySnapshot; docs/design/contracts.md, "One judge"): the
# referee judges exactly these with the same rules.judge. Meaningful where period_end is true.
# (Added after the first bags: bags/README.md: those still read.)
bool period_end                   # the end of a control period of play: the rules apply here
bool defense_has_ball             # a defender or the goalkeeper took the ball in this period
                                  # (HFO checks interceptions along the ball's path)
float64 episode_time              # sim s since the episode started, as the sim counts them
                                  # (a sum of control periods; the header is the bridge clock)
float64 since_touch               # sim s since the attacker's last counted touch (the sim
                                  # counts touches at period ends)
geometry_msgs/Point ball_before   # the ball at the start of this period (a path that crossed
                                  # the goal line between the posts is a goal; NaN: unknown)
