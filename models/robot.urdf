<?xml version="1.0"?>
<!-- Holonomic disk robot: prismatic x, prismatic y and a yaw joint from the world, each actuated.
     station.py sets the radius, the mass and the height from the scene; the collision cylinder is
     rigid (point contact against obstacles) and is filtered against the floor. Units: m, kg. -->
<robot name="disk_robot" xmlns:drake="http://drake.mit.edu">
  <link name="x_carriage">
    <inertial><mass value="0.01"/><inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="y_carriage">
    <inertial><mass value="0.01"/><inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="base">
    <inertial>
      <mass value="20.0"/>
      <inertia ixx="0.3" iyy="0.3" izz="0.3" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual name="body">
      <origin xyz="0 0 0.17"/>
      <geometry><cylinder radius="0.18" length="0.30"/></geometry>
      <material name="robot_orange"><color rgba="0.95 0.55 0.1 1"/></material>
    </visual>
    <visual name="heading">
      <origin xyz="0.09 0 0.33"/>
      <geometry><box size="0.18 0.03 0.01"/></geometry>
      <material name="robot_dark"><color rgba="0.2 0.2 0.2 1"/></material>
    </visual>
    <collision name="body">
      <origin xyz="0 0 0.17"/>
      <geometry><cylinder radius="0.18" length="0.30"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="1.5"/>
        <drake:mu_static value="1.5"/>
      </drake:proximity_properties>
    </collision>
  </link>
  <joint name="x" type="prismatic">
    <parent link="world"/><child link="x_carriage"/><axis xyz="1 0 0"/>
    <limit effort="80" velocity="10"/>
  </joint>
  <joint name="y" type="prismatic">
    <parent link="x_carriage"/><child link="y_carriage"/><axis xyz="0 1 0"/>
    <limit effort="80" velocity="10"/>
  </joint>
  <joint name="yaw" type="continuous">
    <parent link="y_carriage"/><child link="base"/><axis xyz="0 0 1"/>
    <limit effort="20" velocity="10"/>
  </joint>
  <transmission name="tx"><type>transmission_interface/SimpleTransmission</type>
    <joint name="x"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="x"/></transmission>
  <transmission name="ty"><type>transmission_interface/SimpleTransmission</type>
    <joint name="y"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="y"/></transmission>
  <transmission name="tyaw"><type>transmission_interface/SimpleTransmission</type>
    <joint name="yaw"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="yaw"/></transmission>
</robot>
