<?xml version="1.0"?>
<!--
  UR3 (CB3) kinematic chain, written for PanelShield from Universal Robots'
  published standard DH parameters (expanded by hand, no xacro):
    d1 = 0.1519, a2 = -0.24365, a3 = -0.21325, d4 = 0.11235, d5 = 0.08535, d6 = 0.0819 m,
    alpha = pi/2, 0, 0, pi/2, -pi/2, 0.

  Frames:
  - base_link: REP-103 root (x forward, where the arm points at all-zero joints).
  - base, base_link_inertia: the controller's base frame = DH frame 0,
    rotated by pi about z from base_link (as in Universal Robots' ROS
    descriptions: base_link-base_fixed_joint rpy="0 0 pi").
  - Link i (shoulder_link ... wrist_3_link) is DH frame i-1 turned by joint i
    about its z axis; joint i+1's origin is the fixed part Tz(d_i) Tx(a_i)
    Rx(alpha_i) of DH row i. So the chain base_link_inertia -> tool0 is the
    DH product exactly.
  - tool0: DH frame 6, the tool flange as the teach pendant reports it
    (z out of the flange).
  - flange: ROS-Industrial flange frame (x out of the flange):
    x = tool0 z, y = -tool0 x, z = -tool0 y.
  Joint limits: +-2 pi (elbow +-pi, as ROS descriptions cap it); velocities
  180 deg/s for base, shoulder and elbow, 360 deg/s for the wrists. No
  visual, collision or inertial data: this file is for kinematics only.
-->
<robot name="ur3">
  <link name="base_link"/>
  <link name="base_link_inertia"/>
  <link name="base"/>
  <link name="shoulder_link"/>
  <link name="upper_arm_link"/>
  <link name="forearm_link"/>
  <link name="wrist_1_link"/>
  <link name="wrist_2_link"/>
  <link name="wrist_3_link"/>
  <link name="flange"/>
  <link name="tool0"/>
  <joint name="base_link-base_link_inertia" type="fixed">
    <parent link="base_link"/>
    <child link="base_link_inertia"/>
    <origin xyz="0 0 0" rpy="0 0 3.141592653589793"/>
  </joint>
  <joint name="base_link-base_fixed_joint" type="fixed">
    <parent link="base_link"/>
    <child link="base"/>
    <origin xyz="0 0 0" rpy="0 0 3.141592653589793"/>
  </joint>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link_inertia"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="56.0" velocity="3.141592653589793"/>
  </joint>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0 0.1519" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="56.0" velocity="3.141592653589793"/>
  </joint>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="-0.24365 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="28.0" velocity="3.141592653589793"/>
  </joint>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="-0.21325 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="12.0" velocity="6.283185307179586"/>
  </joint>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 0 0.11235" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="12.0" velocity="6.283185307179586"/>
  </joint>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0 0.08535" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="12.0" velocity="6.283185307179586"/>
  </joint>
  <joint name="wrist_3-flange" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="flange"/>
    <origin xyz="0 0 0.0819" rpy="0 -1.5707963267948966 1.5707963267948966"/>
  </joint>
  <joint name="flange-tool0" type="fixed">
    <parent link="flange"/>
    <child link="tool0"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 3.141592653589793 1.5707963267948966"/>
  </joint>
</robot>
