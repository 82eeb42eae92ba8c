<?xml version="1.0"?>
<!-- planar2 written as a URDF by hand (independent of pitom's DH builder), for the URDF loader test:
     joints about z, links along x, CoM 0.36 m / 0.6 m from the joints, Table 5.1 masses and inertias. -->
<robot name="planar2_urdf">
  <link name="base"/>
  <link name="link1">
    <inertial>
      <origin xyz="0.36 0 0" rpy="0 0 0"/>
      <mass value="10"/>
      <inertia ixx="0.5" ixy="0" ixz="0" iyy="0.5" iyz="0" izz="1.0"/>
    </inertial>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0.6 0 0" rpy="0 0 0"/>
      <mass value="21"/>
      <inertia ixx="0.75" ixy="0" ixz="0" iyy="0.75" iyz="0" izz="1.5"/>
    </inertial>
  </link>
  <link name="tool0"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="500" velocity="2"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0.72 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.8" upper="2.8" effort="250" velocity="2"/>
  </joint>
  <joint name="tcp" type="fixed">
    <parent link="link2"/><child link="tool0"/>
    <origin xyz="1.2 0 0" rpy="0 0 0"/>
  </joint>
</robot>
