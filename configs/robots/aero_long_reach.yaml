# A variant of the Aero (configs/robots/aero.yaml) to show that any dual-arm mobile robot
# described in this format plans and verifies end to end: a shorter, wider base (0.60 x 0.52 m
# instead of 0.72 x 0.45 m, wheels moved with it) and longer arms (upper arm +4 cm, forearm
# +5 cm: 9 cm more reach).  Everything else (joints, limits, grasp frames) is the Aero's.
#   tamp-chairs solve domains/school.yaml --robot configs/robots/aero_long_reach.yaml
# The Aero typeF (SEED-Noid-Mover typeF, successor of THK Aero) upper body on its mecanum base,
# written for tamp-chairs from the joint tree of seed_r7_description/typef/noid.urdf (BSD).
# The URDF that pinocchio loads is generated from this file (tamp_chairs.robot.urdf).
#
# Units: metres, radians, m/s, rad/s.  Frames: base_link has its origin on the floor at the
# centre of the base footprint, x forward, z up; all joint frames are parallel at q = 0.
#
# Simplifications (on purpose, for planning):
# - The lifter (a knee/ankle pair with mimic joints) is ONE prismatic joint `lifter_joint` along
#   z with 0.50 m travel: the waist link goes from 0.42 m (q = 0) to 0.92 m above the floor.
#   Its column is two boxes (lower on lifter_base_link, upper hanging below waist_link).
#   The lifter velocity (0.10 m/s) is an estimate.
# - The fingers (thumb joint with the mimic index finger) are left out: the hand is rigid.
# - Mesh collision shapes are replaced by bounding boxes (sizes from the reference; their
#   offsets in the link frames are estimates); cylinders and spheres by enclosing boxes.
# - Cameras, laser and their frames are left out.
name: aero_long_reach
base_link: base_link
# nominal base footprint (length along x, width along y) [m]: what the planners use
footprint: [0.60, 0.52]

joints:
  # --- mobile base (fixed) ---
  - {name: base_to_wheel_base, type: fixed, parent: base_link, child: wheel_base_link, xyz: [0.0, 0.0, 0.075]}
  - {name: wheels_body_to_top, type: fixed, parent: wheel_base_link, child: wheels_top_link, xyz: [0.0, 0.0, 0.115]}
  - {name: wheel_front_left, type: fixed, parent: wheel_base_link, child: wheels_front_left_mecanum, xyz: [0.20, 0.23, 0.0]}
  - {name: wheel_front_right, type: fixed, parent: wheel_base_link, child: wheels_front_right_mecanum, xyz: [0.20, -0.23, 0.0]}
  - {name: wheel_rear_left, type: fixed, parent: wheel_base_link, child: wheels_rear_left_mecanum, xyz: [-0.20, 0.23, 0.0]}
  - {name: wheel_rear_right, type: fixed, parent: wheel_base_link, child: wheels_rear_right_mecanum, xyz: [-0.20, -0.23, 0.0]}
  - {name: wheel_lifter_connector, type: fixed, parent: wheels_top_link, child: lifter_base_link, xyz: [0.0, 0.0, 0.005]}
  # --- lifter: one prismatic joint (simplification of the knee/ankle mimic pair) ---
  - name: lifter_joint
    type: prismatic
    parent: lifter_base_link
    child: waist_link
    xyz: [0.0, 0.0, 0.225]
    axis: [0.0, 0.0, 1.0]
    limit: {lower: 0.0, upper: 0.50, velocity: 0.10}
  # --- waist ---
  - {name: waist_y_joint, type: revolute, parent: waist_link, child: hip_sphere_link, xyz: [0.0, 0.0, 0.01], axis: [0.0, 0.0, 1.0], limit: {lower: -2.09, upper: 2.09, velocity: 0.6}}
  - {name: waist_p_joint, type: revolute, parent: hip_sphere_link, child: hip_center, xyz: [0.0, 0.0, 0.1355], axis: [0.0, 1.0, 0.0], limit: {lower: -0.087, upper: 0.61, velocity: 0.5}}
  - {name: waist_r_joint, type: revolute, parent: hip_center, child: body_link, xyz: [0.0, 0.0, 0.0], axis: [1.0, 0.0, 0.0], limit: {lower: -0.017, upper: 0.017, velocity: 0.4}}
  # --- left arm ---
  - {name: l_shoulder_p_joint, type: revolute, parent: body_link, child: l_shoulder_link, xyz: [-0.01815, 0.1342, 0.3049], axis: [0.0, 0.984808, -0.173648], limit: {lower: -1.535, upper: 0.261, velocity: 0.4}}
  - {name: l_shoulder_r_joint, type: revolute, parent: l_shoulder_link, child: l_shoulder_center, xyz: [0.0, 0.05978, 0.028046], axis: [1.0, 0.0, 0.0], limit: {lower: 0.0, upper: 1.5707, velocity: 0.6}}
  - {name: l_shoulder_y_joint, type: revolute, parent: l_shoulder_center, child: l_upperarm_link, xyz: [0.0, -0.01, -0.127], axis: [0.0, 0.0, 1.0], limit: {lower: -1.5707, upper: 0.785398, velocity: 1.2}}
  - {name: l_elbow_joint, type: revolute, parent: l_upperarm_link, child: l_elbow_link, xyz: [0.035, 0.0, -0.2025], axis: [0.0, 1.0, 0.0], limit: {lower: -3.0, upper: 0.0, velocity: 1.2}}
  - {name: l_wrist_y_joint, type: revolute, parent: l_elbow_link, child: l_forearm_link, xyz: [-0.035, 0.0, -0.07], axis: [0.0, 0.0, 1.0], limit: {lower: -1.5707, upper: 1.5707, velocity: 1.3}}
  - {name: l_wrist_p_joint, type: revolute, parent: l_forearm_link, child: l_wrist_center, xyz: [0.0, 0.0, -0.2455], axis: [0.0, 1.0, 0.0], limit: {lower: -0.087, upper: 0.087, velocity: 0.9}}
  - {name: l_wrist_r_joint, type: revolute, parent: l_wrist_center, child: l_hand_link, xyz: [0.0, 0.0, 0.0], axis: [1.0, 0.0, 0.0], limit: {lower: -1.484, upper: 0.436, velocity: 2.1}}
  # --- neck ---
  - {name: neck_y_joint, type: revolute, parent: body_link, child: neck_link, xyz: [0.0, 0.0, 0.3535], axis: [0.0, 0.0, 1.0], limit: {lower: -2.09, upper: 2.09, velocity: 1.6}}
  - {name: neck_p_joint, type: revolute, parent: neck_link, child: head_base_link, xyz: [0.0, 0.0, 0.1045], axis: [0.0, 1.0, 0.0], limit: {lower: -0.262, upper: 0.96, velocity: 2.1}}
  - {name: neck_r_joint, type: revolute, parent: head_base_link, child: head_link, xyz: [0.0, 0.0, 0.0], axis: [1.0, 0.0, 0.0], limit: {lower: -0.087, upper: 0.087, velocity: 0.9}}
  # --- right arm ---
  - {name: r_shoulder_p_joint, type: revolute, parent: body_link, child: r_shoulder_link, xyz: [-0.01815, -0.1342, 0.3049], axis: [0.0, 0.984808, 0.173648], limit: {lower: -1.535, upper: 0.261, velocity: 0.4}}
  - {name: r_shoulder_r_joint, type: revolute, parent: r_shoulder_link, child: r_shoulder_center, xyz: [0.0, -0.059778, 0.028046], axis: [1.0, 0.0, 0.0], limit: {lower: -1.5707, upper: 0.0, velocity: 0.6}}
  - {name: r_shoulder_y_joint, type: revolute, parent: r_shoulder_center, child: r_upperarm_link, xyz: [0.0, 0.01, -0.127], axis: [0.0, 0.0, 1.0], limit: {lower: -0.785398, upper: 1.5707, velocity: 1.2}}
  - {name: r_elbow_joint, type: revolute, parent: r_upperarm_link, child: r_elbow_link, xyz: [0.035, 0.0, -0.2025], axis: [0.0, 1.0, 0.0], limit: {lower: -3.0, upper: 0.0, velocity: 1.2}}
  - {name: r_wrist_y_joint, type: revolute, parent: r_elbow_link, child: r_forearm_link, xyz: [-0.035, 0.0, -0.07], axis: [0.0, 0.0, 1.0], limit: {lower: -1.5707, upper: 1.5707, velocity: 1.3}}
  - {name: r_wrist_p_joint, type: revolute, parent: r_forearm_link, child: r_wrist_center, xyz: [0.0, 0.0, -0.2455], axis: [0.0, 1.0, 0.0], limit: {lower: -0.087, upper: 0.087, velocity: 0.9}}
  - {name: r_wrist_r_joint, type: revolute, parent: r_wrist_center, child: r_hand_link, xyz: [0.0, 0.0, 0.0], axis: [1.0, 0.0, 0.0], limit: {lower: -0.436, upper: 1.484, velocity: 2.1}}
  # --- tool frames (fixed): grasp point between the fingers, x along the fingers ---
  - {name: l_eef_grasp_joint, type: fixed, parent: l_hand_link, child: l_eef_grasp_link, xyz: [0.0, -0.04, -0.14], rpy: [0.0, 1.5707963268, 0.0]}
  - {name: r_eef_grasp_joint, type: fixed, parent: r_hand_link, child: r_eef_grasp_link, xyz: [0.0, 0.04, -0.14], rpy: [0.0, 1.5707963268, 0.0]}

# joint groups of the whole-body solver
groups:
  lift: [lifter_joint]
  waist: [waist_y_joint, waist_p_joint, waist_r_joint]
  left_arm: [l_shoulder_p_joint, l_shoulder_r_joint, l_shoulder_y_joint, l_elbow_joint, l_wrist_y_joint, l_wrist_p_joint, l_wrist_r_joint]
  right_arm: [r_shoulder_p_joint, r_shoulder_r_joint, r_shoulder_y_joint, r_elbow_joint, r_wrist_y_joint, r_wrist_p_joint, r_wrist_r_joint]
  neck: [neck_y_joint, neck_p_joint, neck_r_joint]

# hands: the link of the hand and its grasp (tool) frame
hands:
  left: {hand: l_hand_link, grasp: l_eef_grasp_link}
  right: {hand: r_hand_link, grasp: r_eef_grasp_link}

# the reset (home) posture; joints not named are 0
reset:
  lifter_joint: 0.30
  l_shoulder_r_joint: 0.15
  r_shoulder_r_joint: -0.15
  l_elbow_joint: -0.40
  r_elbow_joint: -0.40

# the hands' return to the reset posture after a release, in whole-body steps (each the
# solver's step time, longer where a joint would exceed its velocity limit)
reset_steps: 10

# collision boxes: size [x, y, z] [m], pose of the box centre in the link frame
collision_boxes:
  - {name: base, link: wheel_base_link, size: [0.60, 0.52, 0.149], xyz: [0.0, 0.0, 0.0375]}
  - {name: wheel_fl, link: wheels_front_left_mecanum, size: [0.152, 0.046, 0.152]}
  - {name: wheel_fr, link: wheels_front_right_mecanum, size: [0.152, 0.046, 0.152]}
  - {name: wheel_rl, link: wheels_rear_left_mecanum, size: [0.152, 0.046, 0.152]}
  - {name: wheel_rr, link: wheels_rear_right_mecanum, size: [0.152, 0.046, 0.152]}
  - {name: lifter_lower, link: lifter_base_link, size: [0.10, 0.16, 0.225], xyz: [0.0, 0.0, 0.1125]}
  - {name: lifter_upper, link: waist_link, size: [0.09, 0.14, 0.225], xyz: [0.0, 0.0, -0.1125]}
  - {name: hip, link: hip_sphere_link, size: [0.156, 0.156, 0.198], xyz: [0.0, 0.0, 0.099]}
  - {name: body, link: body_link, size: [0.186, 0.371, 0.418], xyz: [0.0, 0.0, 0.181]}
  - {name: neck, link: neck_link, size: [0.048, 0.042, 0.113], xyz: [0.0, 0.0, 0.0565]}
  - {name: head, link: head_link, size: [0.171, 0.180, 0.218], xyz: [0.0, 0.0, 0.109]}
  - {name: l_shoulder, link: l_shoulder_link, size: [0.054, 0.135, 0.086], xyz: [0.0, 0.03, 0.0], rpy: [-0.174532925, 0.0, 0.0]}
  - {name: l_shoulder_center, link: l_shoulder_center, size: [0.066, 0.062, 0.142], xyz: [0.0, 0.0, -0.06]}
  - {name: l_upperarm, link: l_upperarm_link, size: [0.076, 0.065, 0.22], xyz: [-0.005, 0.0, -0.10]}
  - {name: l_elbow, link: l_elbow_link, size: [0.06, 0.051, 0.075], xyz: [-0.035, 0.0, -0.03]}
  - {name: l_forearm, link: l_forearm_link, size: [0.061, 0.078, 0.266], xyz: [0.0, 0.0, -0.133]}
  - {name: l_hand, link: l_hand_link, size: [0.036, 0.070, 0.120], xyz: [0.0, 0.0, -0.06]}
  - {name: r_shoulder, link: r_shoulder_link, size: [0.054, 0.135, 0.086], xyz: [0.0, -0.03, 0.0], rpy: [0.174532925, 0.0, 0.0]}
  - {name: r_shoulder_center, link: r_shoulder_center, size: [0.066, 0.062, 0.142], xyz: [0.0, 0.0, -0.06]}
  - {name: r_upperarm, link: r_upperarm_link, size: [0.076, 0.065, 0.22], xyz: [-0.005, 0.0, -0.10]}
  - {name: r_elbow, link: r_elbow_link, size: [0.06, 0.051, 0.075], xyz: [-0.035, 0.0, -0.03]}
  - {name: r_forearm, link: r_forearm_link, size: [0.061, 0.078, 0.266], xyz: [0.0, 0.0, -0.133]}
  - {name: r_hand, link: r_hand_link, size: [0.036, 0.070, 0.120], xyz: [0.0, 0.0, -0.06]}

# boxes that make the 2D planning body (at the reset posture)
# (the arms are left out: they move, and at the reset posture they stay inside the base outline)
planning_boxes: [base, wheel_fl, wheel_fr, wheel_rl, wheel_rr, lifter_lower, lifter_upper, hip, body, neck, head]

# grasps on the chair backrest (chair frame: origin at the footprint centre on the floor,
# x forward away from the backrest, y left, z up).  The grasp frame's x points along the
# fingers.  Positions follow the chair's dimensions; the orientations were chosen where the arm
# reaches them from the reset posture with margin to its joint limits (arms only, base within
# +-3 cm / +-5 deg of its nominal pose); the mirrored hand/mode uses the mirror image.
grasp:
  # base pose (x [m], y [m], yaw [rad]) in the chair frame for each grasp mode
  base_in_chair:
    two_arm: [-0.70, 0.0, 0.0]   # p1: behind the backrest, both hands on it
    right: [-0.50, 0.60, 0.0]    # p2: further out than the Aero's (the base is wider)
    left: [-0.50, -0.60, 0.0]    # p3: mirrored, left hand
  # more one-arm stances (x [m], y [m], yaw [rad]) with the same hand targets, tried after p2/p3
  # where those collide or cannot be reached (a chair with its back to a wall or a table):
  # further forward along the chair's side, or turned away from it.  Every one was checked to
  # be reachable by the arms-only QP from the reset posture and clear of the chair; the script
  # scripts/grasp_stances.py lists the reachable ones of a grid.
  extra_stances:
    # (this robot's, from scripts/grasp_stances.py right --robot configs/robots/aero_long_reach.yaml)
    right: [[-0.30, 0.70, 0.0], [-0.50, 0.60, 0.5236], [-0.60, 0.50, 0.5236], [-0.70, 0.40, 0.5236], [-0.80, 0.40, 1.0472]]
    left: [[-0.30, -0.70, 0.0], [-0.50, -0.60, -0.5236], [-0.60, -0.50, -0.5236], [-0.70, -0.40, -0.5236], [-0.80, -0.40, -1.0472]]
  # two-arm: both hands on the backrest's top edge, mid-slab, at y = +-half_span
  two_arm_half_span: 0.17
  two_arm_below_top: 0.05
  two_arm_rpy: [1.274, 0.257, -0.339]    # the left hand; the right hand is mirrored
  # one-arm: the hand at the backrest's side edge on the robot's side, fingers down
  one_arm_edge_inset: 0.02
  one_arm_below_top: 0.24
  one_arm_rpy: [-0.28, 1.386, 1.405]     # the right hand (mode right); mode left is mirrored
  # stow push: the grasp point on the backrest's rear face (one-arm y and orientation)
  push_below_top: 0.24
