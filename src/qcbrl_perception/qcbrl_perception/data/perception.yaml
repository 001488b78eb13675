# Parameters of perception_node (ROS 2 --params-file layout) and of the perception pipeline,
# read by `qcbrl perception tune` and `qcbrl bench perception` too. Every name is declared once in
# qcbrl_perception/config.py (PARAMETERS: default, meaning, range); unknown names are errors.
# Colour ranges h/s/v_min/max are OpenCV HSV (H 0-179, S and V 0-255); h_min > h_max wraps through
# hue 0 (red). `qcbrl perception tune --render --out DIR` (or --bag PATH) writes the masks they give.
perception_node:
  ros__parameters:
    camera:
      # OP3 head camera (head tilt -0.5 rad), measured on the humanoid bench frames (74% walking):
      # mean of the true pose; standing 0.433 m / 0.507 rad, walking 0.430 m / 0.43 rad
      height: 0.430  # optical centre above the ground [m] [0.05, 3]
      pitch: 0.452  # downward tilt of the optical axis [rad] [-0.5, 1.5]
      yaw: 0.0  # pan of the optical axis, CCW from the front [rad] [-3.1416, 3.1416]
      offset_x: 0.036  # optical centre ahead of the robot origin (torso) [m] [-0.5, 0.5]
    morphology:
      open_kernel: 3  # opening kernel size [px] on every mask (<2 off) [0, 15]
    colour:
      # colour constancy: the channels are scaled so that the field looks this colour (gain from
      # its green, red/blue along the colour-temperature axis); `qcbrl perception tune --fit`
      # measures it (the median field colour of the frames the ranges were fitted on)
      constancy: true
      field_r: 36.0  # the field's reference colour (0-255)
      field_g: 119.0
      field_b: 36.0
      max_gain: 2.0  # largest channel gain of the correction [1, 8]
    denoise:
      sigma: 2.5  # estimated noise [grey levels] above which a frame gets a 3x3 box filter (0: always)
    ball:
      h_min: 6
      h_max: 25
      s_min: 120
      s_max: 255
      v_min: 30
      v_max: 255
      enabled: true  # detect the ball
      radius: 0.07  # ball radius [m] [0.01, 0.5]
      min_area: 6  # smallest ball blob [px] [1, 100000]
      min_fill: 0.5  # smallest blob area / bounding box area for a ball [0, 1]
      max_aspect: 1.8  # largest bounding box elongation for a ball [1, 10]
      max_size_error: 0.4  # largest relative difference of size and ground-plane distances [0.01, 10]
      max_roundness: 0.2  # largest RMS edge distance from the fitted silhouette / its radius [0.01, 1]
      min_arc: 0.15  # least share of the circumference the uncut edge must span [0.05, 1]
      min_confidence: 0.25  # least confidence of a reported ball [0, 1]
    goalpost:
      h_min: 20
      h_max: 42
      s_min: 60
      s_max: 255
      v_min: 50
      v_max: 255
      enabled: true  # detect the goalposts
      radius: 0.05  # goalpost radius [m] [0.005, 0.5]
      min_area: 15  # smallest goalpost blob [px] [1, 100000]
      min_elongation: 1.5  # smallest height / width of a goalpost blob not cut by the image border
      min_size_px: 12  # narrowest post [px] placed by its width when its foot is below the image
      max_distance: 8.0  # farthest a goalpost can be from a robot in the attacked half [m]
      goal_width: 2.7  # distance between the posts' centres [m] [0.1, 20]
      width_tolerance: 0.35  # relative tolerance on the seen post spacing before sides are called unknown
    defender:
      h_min: 140
      h_max: 160
      s_min: 120
      s_max: 255
      v_min: 20
      v_max: 255
      enabled: true  # detect defenders
    goalkeeper:
      h_min: 170
      h_max: 5
      s_min: 120
      s_max: 255
      v_min: 40
      v_max: 255
      enabled: true  # detect goalkeepers
    attacker:
      h_min: 0
      h_max: 179
      s_min: 0
      s_max: 40
      v_min: 200
      v_max: 255
      enabled: false  # detect (white) attackers; off: field lines are white
    robot:
      radius: 0.08  # robot centre behind its nearest seen edge [m] [0, 1]
      half_width: 0.13  # half the width of a robot [m] [0.01, 1]
      foot_height: 0.03  # height of a robot's lowest coloured pixel above the ground (grey soles) [m]
      height: 0.51  # height of a robot [m] (size cross-check) [0.05, 3]
      min_area: 40  # smallest robot blob [px] [1, 100000]
      close_kernel: 5  # closing kernel [px] joining a robot's parts [0, 31]
      sole_s_max: 60  # soles under a robot's lowest coloured pixel: highest saturation
      sole_v_max: 120  # ... and highest value (0: no check; no soles: the distance is an upper bound)
    confidence:
      size_tolerance: 0.25  # relative disagreement of ground and size distances that halves the confidence
    node:
      frame_buffer: 30  # camera frames kept to pair with decisions [1, 1000]
      decision_timeout: 2.0  # seconds a decision waits for its frame before a not-visible state is sent
      warn_period: 5.0  # least seconds between two warnings of a kind [0, 3600]
      output_frame_id: "base_footprint"  # frame_id of detections and states
      decision_topic: "sim/decision_point"  # topic of the sim bridge's decision points
