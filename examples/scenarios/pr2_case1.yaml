# Case 1's pattern on Willow Garage's PR2, from its public URDF in examples/robot (shipped,
# with its licence: examples/robot/README.md; loaded with strict_urdf: false for its
# placeholder inertias and zero limits). Two paddles attached to the wrist roll links by the
# scenario: each paddle's surface 15 cm beyond the wrist along the gripper, its normal the
# wrist's z axis, its x axis the wrist's y axis (mount rotated a quarter turn about the
# normal, so that the rest orientation is the world's with the gripper pointing forward).
# PR2 stands at y = 0.5 m facing -y, its base 0.6 m below the world origin; the torso lift
# (0.013 m/s) is locked at 0.15 m, the head, laser tilt and grippers too.
name: pr2_case1
ball: {position: [0.25, 0.0, 0.4], velocity: [1.65, -0.2, 0.05]}
schedule:
  intervals: [0.3, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5]
  rule: previous_impact
  first_target: [0.0, 0.0, 0.0]
# every plan previewed against PR2's limits before it is committed, refused beyond them
timing: {mode: fixed, check: true, on_infeasible: refuse}
rest:
  right: {position: [0.0, 0.0, -0.1], rpy: [0, 0, 0]}
  left:  {position: [0.7, 0.0, -0.1], rpy: [0, 0, 0]}
paddles: robot
robot:
  urdf: ../robot/pr2.urdf
  strict_urdf: false
  position: [0.35, 0.5, -0.6]
  rpy: [0, 0, -1.5707963267948966]
  paddles:
    right: {frame: right_paddle, link: r_wrist_roll_link, position: [0.15, 0, 0], rpy: [0, 0, 1.5707963267948966]}
    left:  {frame: left_paddle, link: l_wrist_roll_link, position: [0.15, 0, 0], rpy: [0, 0, 1.5707963267948966]}
  locked_joints: [torso_lift_joint, head_pan_joint, head_tilt_joint, laser_tilt_mount_joint, r_gripper_l_finger_joint, r_gripper_r_finger_joint, l_gripper_l_finger_joint, l_gripper_r_finger_joint]
  initial_guess: {torso_lift_joint: 0.15, r_shoulder_pan_joint: -0.3, r_shoulder_lift_joint: 1.0, r_elbow_flex_joint: -1.0, r_wrist_flex_joint: -0.1,
                  l_shoulder_pan_joint: 0.3, l_shoulder_lift_joint: 1.0, l_elbow_flex_joint: -1.0, l_wrist_flex_joint: -0.1}
  paddle_radius: 0.15
output: juggler_output/pr2_case1
