<?xml version="1.0"?>
<!-- A 30 cm stick, held at its grip end. The grip frame is where the hand holds it; the stick
     extends along the grip frame's +x axis to the tip frame. -->
<robot name="stick">
  <link name="stick_grip"/>
  <link name="stick_shaft">
    <visual>
      <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.008" length="0.30"/></geometry>
      <material name="wood"><color rgba="0.55 0.35 0.15 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.008" length="0.30"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0.15 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="3.8e-4" iyz="0" izz="3.8e-4"/>
    </inertial>
  </link>
  <link name="stick_tip"/>
  <joint name="stick_grip_to_shaft" type="fixed">
    <parent link="stick_grip"/>
    <child link="stick_shaft"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="stick_shaft_to_tip" type="fixed">
    <parent link="stick_shaft"/>
    <child link="stick_tip"/>
    <origin xyz="0.30 0 0" rpy="0 0 0"/>
  </joint>
</robot>
