<?xml version="1.0"?>
<!-- A three-link test arm for the replay page (tests/browser): a box, two links drawn from
     an STL mesh shipped beside it (one named by a relative path, one by package://), and a
     tool whose mesh is not shipped (drawn from its collision cylinder instead). -->
<robot name="mesh_arm">
  <link name="base">
    <visual><geometry><box size="0.2 0.2 0.1"/></geometry><material name="grey"><color rgba="0.5 0.5 0.5 1"/></material></visual>
  </link>
  <link name="link1">
    <inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <visual><geometry><mesh filename="meshes/tetra.stl"/></geometry></visual>
  </link>
  <link name="link2">
    <inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <visual><geometry><mesh filename="package://mesh_arm/meshes/tetra.stl"/></geometry></visual>
  </link>
  <link name="tool">
    <visual><geometry><mesh filename="package://mesh_arm/meshes/missing.stl"/></geometry></visual>
    <collision><origin xyz="0.05 0 0" rpy="0 1.5708 0"/><geometry><cylinder radius="0.02" length="0.1"/></geometry></collision>
  </link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="link1"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="link1"/><child link="link2"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j3" type="fixed"><parent link="link2"/><child link="tool"/><origin xyz="0.3 0 0" rpy="0 0 0"/></joint>
</robot>
