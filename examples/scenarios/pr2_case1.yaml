# Case 1's pattern on Willow Garage's PR2, from its public URDF in examples/robot (shipped,
# with its licence: examples/robot/README.md; loaded with strict_urdf: false, since its
# placeholder inertias break the triangle inequality: docs/bad_input.md). Two paddles
# attached to the wrists by the scenario (the URDF is not edited): each paddle's surface
# is 12 cm beyond the wrist roll link along the forearm and 6 cm above it (over the
# gripper, which would otherwise rise through the disk), its normal the link's z axis (up
# with the gripper level). PR2 stands at y = 0.6 m facing -y (the world x axis runs from
# its right arm to its left), its base 0.9 m below the world origin on a floor at -0.9 m,
# the torso lifted 0.1 m (locked, as the head, the laser and the grippers).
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
world: {floor_height: -0.9}
robot:
  urdf: ../robot/pr2.urdf
  strict_urdf: false
  position: [0.35, 0.6, -0.9]
  rpy: [0, 0, -1.5707963267948966]
  paddles:
    right: {frame: right_paddle, link: r_wrist_roll_link, position: [0.12, 0, 0.06], rpy: [0, 0, 0]}
    left:  {frame: left_paddle, link: l_wrist_roll_link, position: [0.12, 0, 0.06], rpy: [0, 0, 0]}
  locked_joints: [torso_lift_joint, head_pan_joint, head_tilt_joint, laser_tilt_mount_joint,
                  r_gripper_l_finger_joint, r_gripper_l_finger_tip_joint, r_gripper_l_parallel_root_joint,
                  r_gripper_r_finger_joint, r_gripper_r_finger_tip_joint, r_gripper_r_parallel_root_joint,
                  l_gripper_l_finger_joint, l_gripper_l_finger_tip_joint, l_gripper_l_parallel_root_joint,
                  l_gripper_r_finger_joint, l_gripper_r_finger_tip_joint, l_gripper_r_parallel_root_joint]
  initial_guess: {torso_lift_joint: 0.1,
                  r_shoulder_pan_joint: -0.3, r_shoulder_lift_joint: 0.6, r_elbow_flex_joint: -1.2, r_wrist_flex_joint: -0.6,
                  l_shoulder_pan_joint: 0.3, l_shoulder_lift_joint: 0.6, l_elbow_flex_joint: -1.2, l_wrist_flex_joint: -0.6}
  paddle_radius: 0.15
output: juggler_output/pr2_case1
