<?xml version="1.0"?>
<!--
  Denso VS060, kinematics as in the public URDF (denso_robot_ros, vs060_description/vs060.urdf)
  with the limits of its MoveIt config (shared/reference/hardware-facts.md); ArmModel::vs060()
  is drift-tested against this file (drivers/kinematics/tests/urdf.rs).

  Extension: `acceleration` on <limit> (rad/s²; MoveIt's max_acceleration). URDF has no
  acceleration limit and urdfdom ignores unknown attributes.

  Collision: one capsule per moving link (<capsule>, the Drake/urdf-rs extension: a cylinder of
  `length` along z with hemispherical caps of `radius`), a cylinder for the base. The radii are
  estimates fitted to the link offsets, not taken from the vendor's CAD meshes; they leave every
  non-adjacent pair clear at q = 0 and over the whole J5 range with the other joints at 0.
-->
<robot name="vs060">
  <link name="base_link">
    <collision>
      <origin xyz="0 0 0.085" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.17"/></geometry>
    </collision>
  </link>
  <link name="J1">
    <collision>
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <geometry><capsule radius="0.075" length="0.10"/></geometry>
    </collision>
  </link>
  <link name="J2">
    <collision>
      <origin xyz="0 0 0.1525" rpy="0 0 0"/>
      <geometry><capsule radius="0.06" length="0.305"/></geometry>
    </collision>
  </link>
  <link name="J3">
    <collision>
      <origin xyz="-0.01 0 0.06" rpy="0 0 0"/>
      <geometry><capsule radius="0.055" length="0.12"/></geometry>
    </collision>
  </link>
  <link name="J4">
    <collision>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><capsule radius="0.045" length="0.04"/></geometry>
    </collision>
  </link>
  <link name="J5">
    <collision>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><capsule radius="0.04" length="0.04"/></geometry>
    </collision>
  </link>
  <link name="J6">
    <collision>
      <origin xyz="0 0 -0.005" rpy="0 0 0"/>
      <geometry><capsule radius="0.03" length="0.01"/></geometry>
    </collision>
  </link>

  <joint name="joint_1" type="revolute">
    <parent link="base_link"/>
    <child link="J1"/>
    <origin xyz="0 0 0.1815" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.96706" upper="2.96706" effort="1" velocity="3.927" acceleration="19.73"/>
  </joint>
  <joint name="joint_2" type="revolute">
    <parent link="J1"/>
    <child link="J2"/>
    <origin xyz="0 0 0.1635" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.094395" upper="2.094395" effort="1" velocity="2.618" acceleration="16.84"/>
  </joint>
  <joint name="joint_3" type="revolute">
    <parent link="J2"/>
    <child link="J3"/>
    <origin xyz="0 0 0.305" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.181662" upper="2.70526" effort="1" velocity="2.858" acceleration="20.71"/>
  </joint>
  <joint name="joint_4" type="revolute">
    <parent link="J3"/>
    <child link="J4"/>
    <origin xyz="-0.010 0 0.1645" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.712389" upper="4.712389" effort="1" velocity="3.927" acceleration="20.97"/>
  </joint>
  <joint name="joint_5" type="revolute">
    <parent link="J4"/>
    <child link="J5"/>
    <origin xyz="0 0 0.1355" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.094395" upper="2.094395" effort="1" velocity="3.022" acceleration="23.72"/>
  </joint>
  <joint name="joint_6" type="revolute">
    <parent link="J5"/>
    <child link="J6"/>
    <origin xyz="0 0 0.070" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185" upper="6.283185" effort="1" velocity="6.283" acceleration="33.51"/>
  </joint>
</robot>
