<?xml version="1.0"?>
<!-- juggler semi-humanoid: 21 joints (omnidirectional base x, y, yaw; 2-joint torso;
     pan-tilt neck with two cameras; two 7-joint arms), a 0.15 m radius paddle fixed at
     each hand (paddle frame: origin at the centre of the hitting surface, z = outward
     normal). Placed in the world frame of the case studies (z up): the robot stands at
     world (0.35, 0.42), facing -y, floor at z = -0.9, so that with the base at zero the
     paddles rest at (0, 0, -0.1) (right) and (0.7, 0, -0.1) (left) with normal +z.
     Robot frames: x forward, y left, z up. Arms hang along -z at q = 0, palms forward.
     Arm joint velocity limits are those of a fast industrial arm (KUKA KR 6 R900 Agilus:
     5.2 to 10.7 rad/s): case 3 of the paper needs paddle speeds near 2.2 m/s and 35 m/s^2.
     Hand-written for the juggler project (no meshes: kinematics and inertias only). -->
<robot name="juggler_semi_humanoid">
  <!-- world frame of the case studies -->
  <link name="world"/>
  <!-- floor point under the robot, robot heading (x forward = world -y) -->
  <link name="odom"/>
  <joint name="world_to_odom" type="fixed">
    <parent link="world"/>
    <child link="odom"/>
    <origin xyz="0.35 0.42 -0.9" rpy="0 0 -1.570796327"/>
  </joint>
  <!-- omnidirectional base: x, y slides and yaw -->
  <link name="base_x_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="base_x" type="prismatic">
    <parent link="odom"/>
    <child link="base_x_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2" upper="2" effort="500" velocity="1"/>
  </joint>
  <link name="base_y_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="base_y" type="prismatic">
    <parent link="base_x_link"/>
    <child link="base_y_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="500" velocity="1"/>
  </joint>
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <mass value="40"/>
      <inertia ixx="1.13333" ixy="0" ixz="0" iyy="1.13333" iyz="0" izz="1.66667"/>
    </inertial>
  </link>
  <joint name="base_yaw" type="continuous">
    <parent link="base_y_link"/>
    <child link="base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="200" velocity="2"/>
  </joint>
  <!-- torso: yaw, then pitch (positive bends forward) -->
  <link name="torso_yaw_link">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="3"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.015"/>
    </inertial>
  </link>
  <joint name="torso_yaw" type="revolute">
    <parent link="base_link"/>
    <child link="torso_yaw_link"/>
    <origin xyz="0 0 0.45" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" effort="150" velocity="1.5"/>
  </joint>
  <link name="torso_link">
    <inertial>
      <origin xyz="0 0 0.3" rpy="0 0 0"/>
      <mass value="15"/>
      <inertia ixx="0.5945" ixy="0" ixz="0" iyy="0.522" iyz="0" izz="0.2165"/>
    </inertial>
  </link>
  <joint name="torso_pitch" type="revolute">
    <parent link="torso_yaw_link"/>
    <child link="torso_link"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.35" upper="0.6" effort="300" velocity="1.5"/>
  </joint>
  <!-- neck: pan, then tilt (positive looks down) -->
  <link name="neck_pan_link">
    <inertial>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000379167" ixy="0" ixz="0" iyy="0.000379167" iyz="0" izz="0.000225"/>
    </inertial>
  </link>
  <joint name="neck_pan" type="revolute">
    <parent link="torso_link"/>
    <child link="neck_pan_link"/>
    <origin xyz="0 0 0.62" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.6" upper="1.6" effort="10" velocity="5"/>
  </joint>
  <link name="head_link">
    <inertial>
      <origin xyz="0.03 0 0.06" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.00565" ixy="0" ixz="0" iyy="0.0049" iyz="0" izz="0.00565"/>
    </inertial>
  </link>
  <joint name="neck_tilt" type="revolute">
    <parent link="neck_pan_link"/>
    <child link="head_link"/>
    <origin xyz="0 0 0.08" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.6" upper="1.3" effort="10" velocity="5"/>
  </joint>
  <!-- cyclopean point between the cameras, x along the optical axes -->
  <link name="gaze_frame"/>
  <joint name="head_to_gaze" type="fixed">
    <parent link="head_link"/>
    <child link="gaze_frame"/>
    <origin xyz="0.08 0 0.08" rpy="0 0 0"/>
  </joint>
  <!-- optical frames: z along the optical axis, x right, y down -->
  <link name="camera_left_optical"/>
  <joint name="head_to_camera_left" type="fixed">
    <parent link="head_link"/>
    <child link="camera_left_optical"/>
    <origin xyz="0.08 0.035 0.08" rpy="-1.570796327 0 -1.570796327"/>
  </joint>
  <link name="camera_right_optical"/>
  <joint name="head_to_camera_right" type="fixed">
    <parent link="head_link"/>
    <child link="camera_right_optical"/>
    <origin xyz="0.08 -0.035 0.08" rpy="-1.570796327 0 -1.570796327"/>
  </joint>
  <!-- right arm: shoulder pitch (negative lifts forward), roll, yaw; elbow; forearm roll; wrist pitch, deviation -->
  <link name="r_shoulder_pitch_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.00175" ixy="0" ixz="0" iyy="0.00175" iyz="0" izz="0.0015"/>
    </inertial>
  </link>
  <joint name="r_shoulder_pitch" type="revolute">
    <parent link="torso_link"/>
    <child link="r_shoulder_pitch_link"/>
    <origin xyz="0 -0.2 0.5" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3" upper="1" effort="80" velocity="6"/>
  </joint>
  <link name="r_shoulder_roll_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.00145833" ixy="0" ixz="0" iyy="0.00145833" iyz="0" izz="0.00125"/>
    </inertial>
  </link>
  <joint name="r_shoulder_roll" type="revolute">
    <parent link="r_shoulder_pitch_link"/>
    <child link="r_shoulder_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.6" upper="0.5" effort="80" velocity="6"/>
  </joint>
  <link name="r_upper_arm_link">
    <inertial>
      <origin xyz="0 0 -0.16" rpy="0 0 0"/>
      <mass value="1.8"/>
      <inertia ixx="0.0162713" ixy="0" ixz="0" iyy="0.0162713" iyz="0" izz="0.0018225"/>
    </inertial>
  </link>
  <joint name="r_shoulder_yaw" type="revolute">
    <parent link="r_shoulder_roll_link"/>
    <child link="r_upper_arm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="40" velocity="6.5"/>
  </joint>
  <link name="r_forearm_link">
    <inertial>
      <origin xyz="0 0 -0.075" rpy="0 0 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.0020475" ixy="0" ixz="0" iyy="0.0020475" iyz="0" izz="0.00072"/>
    </inertial>
  </link>
  <joint name="r_elbow" type="revolute">
    <parent link="r_upper_arm_link"/>
    <child link="r_forearm_link"/>
    <origin xyz="0 0 -0.32" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="0.05" effort="40" velocity="6.5"/>
  </joint>
  <link name="r_forearm_roll_link">
    <inertial>
      <origin xyz="0 0 -0.075" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.001745" ixy="0" ixz="0" iyy="0.001745" iyz="0" izz="0.00049"/>
    </inertial>
  </link>
  <joint name="r_forearm_roll" type="revolute">
    <parent link="r_forearm_link"/>
    <child link="r_forearm_roll_link"/>
    <origin xyz="0 0 -0.15" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8" upper="2.8" effort="20" velocity="8"/>
  </joint>
  <link name="r_wrist_pitch_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.00013" ixy="0" ixz="0" iyy="0.00013" iyz="0" izz="0.000135"/>
    </inertial>
  </link>
  <joint name="r_wrist_pitch" type="revolute">
    <parent link="r_forearm_roll_link"/>
    <child link="r_wrist_pitch_link"/>
    <origin xyz="0 0 -0.15" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="10" velocity="8"/>
  </joint>
  <!-- right hand with the paddle (disk 0.15 m radius, mass included) -->
  <link name="r_hand_link">
    <inertial>
      <origin xyz="0.01 0 -0.06" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.00104" ixy="0" ixz="0" iyy="0.0008" iyz="0" izz="0.0004"/>
    </inertial>
  </link>
  <joint name="r_wrist_dev" type="revolute">
    <parent link="r_wrist_pitch_link"/>
    <child link="r_hand_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.2" upper="1.2" effort="10" velocity="10"/>
  </joint>
  <!-- right paddle: origin at the hitting-surface centre, z = outward normal (palm) -->
  <link name="right_paddle"/>
  <joint name="r_hand_to_paddle" type="fixed">
    <parent link="r_hand_link"/>
    <child link="right_paddle"/>
    <origin xyz="0.03 0 -0.1" rpy="1.570796327 0 1.570796327"/>
  </joint>
  <!-- left arm: shoulder pitch (negative lifts forward), roll, yaw; elbow; forearm roll; wrist pitch, deviation -->
  <link name="l_shoulder_pitch_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.00175" ixy="0" ixz="0" iyy="0.00175" iyz="0" izz="0.0015"/>
    </inertial>
  </link>
  <joint name="l_shoulder_pitch" type="revolute">
    <parent link="torso_link"/>
    <child link="l_shoulder_pitch_link"/>
    <origin xyz="0 0.2 0.5" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3" upper="1" effort="80" velocity="6"/>
  </joint>
  <link name="l_shoulder_roll_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.00145833" ixy="0" ixz="0" iyy="0.00145833" iyz="0" izz="0.00125"/>
    </inertial>
  </link>
  <joint name="l_shoulder_roll" type="revolute">
    <parent link="l_shoulder_pitch_link"/>
    <child link="l_shoulder_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="1.6" effort="80" velocity="6"/>
  </joint>
  <link name="l_upper_arm_link">
    <inertial>
      <origin xyz="0 0 -0.16" rpy="0 0 0"/>
      <mass value="1.8"/>
      <inertia ixx="0.0162713" ixy="0" ixz="0" iyy="0.0162713" iyz="0" izz="0.0018225"/>
    </inertial>
  </link>
  <joint name="l_shoulder_yaw" type="revolute">
    <parent link="l_shoulder_roll_link"/>
    <child link="l_upper_arm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="40" velocity="6.5"/>
  </joint>
  <link name="l_forearm_link">
    <inertial>
      <origin xyz="0 0 -0.075" rpy="0 0 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.0020475" ixy="0" ixz="0" iyy="0.0020475" iyz="0" izz="0.00072"/>
    </inertial>
  </link>
  <joint name="l_elbow" type="revolute">
    <parent link="l_upper_arm_link"/>
    <child link="l_forearm_link"/>
    <origin xyz="0 0 -0.32" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="0.05" effort="40" velocity="6.5"/>
  </joint>
  <link name="l_forearm_roll_link">
    <inertial>
      <origin xyz="0 0 -0.075" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.001745" ixy="0" ixz="0" iyy="0.001745" iyz="0" izz="0.00049"/>
    </inertial>
  </link>
  <joint name="l_forearm_roll" type="revolute">
    <parent link="l_forearm_link"/>
    <child link="l_forearm_roll_link"/>
    <origin xyz="0 0 -0.15" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8" upper="2.8" effort="20" velocity="8"/>
  </joint>
  <link name="l_wrist_pitch_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.00013" ixy="0" ixz="0" iyy="0.00013" iyz="0" izz="0.000135"/>
    </inertial>
  </link>
  <joint name="l_wrist_pitch" type="revolute">
    <parent link="l_forearm_roll_link"/>
    <child link="l_wrist_pitch_link"/>
    <origin xyz="0 0 -0.15" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="10" velocity="8"/>
  </joint>
  <!-- left hand with the paddle (disk 0.15 m radius, mass included) -->
  <link name="l_hand_link">
    <inertial>
      <origin xyz="0.01 0 -0.06" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.00104" ixy="0" ixz="0" iyy="0.0008" iyz="0" izz="0.0004"/>
    </inertial>
  </link>
  <joint name="l_wrist_dev" type="revolute">
    <parent link="l_wrist_pitch_link"/>
    <child link="l_hand_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.2" upper="1.2" effort="10" velocity="10"/>
  </joint>
  <!-- left paddle: origin at the hitting-surface centre, z = outward normal (palm) -->
  <link name="left_paddle"/>
  <joint name="l_hand_to_paddle" type="fixed">
    <parent link="l_hand_link"/>
    <child link="left_paddle"/>
    <origin xyz="0.03 0 -0.1" rpy="1.570796327 0 1.570796327"/>
  </joint>
</robot>
