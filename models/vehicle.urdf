<?xml version="1.0"?>
<!-- The large vehicle that needs the corridor: a disk of diameter W (station.py sets it), visual only.
     It never pushes, so it has no collision geometry; it is moved kinematically along the corridor. -->
<robot name="vehicle" xmlns:drake="http://drake.mit.edu">
  <link name="x_carriage">
    <inertial><mass value="0.01"/><inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="base">
    <inertial><mass value="100.0"/><inertia ixx="10" iyy="10" izz="10" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual name="body">
      <origin xyz="0 0 0.3"/>
      <geometry><cylinder radius="0.5" length="0.6"/></geometry>
      <material name="vehicle_blue"><color rgba="0.2 0.4 0.85 0.6"/></material>
    </visual>
  </link>
  <joint name="x" type="prismatic">
    <parent link="world"/><child link="x_carriage"/><axis xyz="1 0 0"/>
  </joint>
  <joint name="y" type="prismatic">
    <parent link="x_carriage"/><child link="base"/><axis xyz="0 1 0"/>
  </joint>
</robot>
