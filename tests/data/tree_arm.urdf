<?xml version="1.0"?>
<!-- Test robot: a branching tree with continuous, revolute and prismatic joints
     (nq = 6, nv = 4), with joint damping and friction. -->
<robot name="tree_arm">
  <link name="base"/>
  <joint name="yaw" type="continuous">
    <parent link="base"/><child link="trunk"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit effort="20" velocity="4"/>
    <dynamics damping="0.1" friction="0.2"/>
  </joint>
  <link name="trunk">
    <inertial><origin xyz="0.02 0.01 0.15"/><mass value="1.5"/>
      <inertia ixx="0.02" ixy="0.001" ixz="0.0" iyy="0.025" iyz="0.0" izz="0.01"/></inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="trunk"/><child link="upper"/>
    <origin xyz="0.05 0 0.3" rpy="0.1 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="15" velocity="3"/>
    <dynamics damping="0.05" friction="0.1"/>
  </joint>
  <link name="upper">
    <inertial><origin xyz="0.15 0 0"/><mass value="1.0"/>
      <inertia ixx="0.002" ixy="0" ixz="0.0005" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="slide" type="prismatic">
    <parent link="upper"/><child link="slider"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.1" upper="0.2" effort="50" velocity="0.5"/>
    <dynamics damping="1.0" friction="0.5"/>
  </joint>
  <link name="slider">
    <inertial><origin xyz="0.05 0 0"/><mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="wrist" type="continuous">
    <parent link="trunk"/><child link="side"/>
    <origin xyz="0 0.1 0.2" rpy="0 0.3 0"/><axis xyz="1 0 0"/>
    <limit effort="5" velocity="6"/>
  </joint>
  <link name="side">
    <inertial><origin xyz="0 0.05 0.02"/><mass value="0.3"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0003"/></inertial>
  </link>
</robot>
