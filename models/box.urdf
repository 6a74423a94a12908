<?xml version="1.0"?>
<!-- Movable obstacle template: world -> prismatic z carriage (gives the floor a normal load) ->
     planar joint (x, y, yaw) -> body. The body frame is at the centre of the prism. station.py sets
     the geometry (box, cylinder or convex polygon mesh), the mass and the inertia from the scene.
     The collision is rigid hydroelastic, pressed into a compliant floor half-space: the floor
     friction acts as a pressure patch over the footprint. Units: m, kg. -->
<robot name="obstacle" xmlns:drake="http://drake.mit.edu">
  <link name="carriage">
    <inertial><mass value="0.01"/><inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="body">
    <inertial>
      <mass value="10.0"/>
      <inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual name="visual">
      <geometry><box size="0.8 0.5 0.5"/></geometry>
      <material name="movable_tan"><color rgba="0.80 0.62 0.38 1"/></material>
    </visual>
    <collision name="collision">
      <geometry><box size="0.8 0.5 0.5"/></geometry>
      <drake:proximity_properties>
        <drake:rigid_hydroelastic/>
        <drake:mesh_resolution_hint value="0.05"/>
        <drake:mu_dynamic value="0.3"/>
        <drake:mu_static value="0.3"/>
      </drake:proximity_properties>
    </collision>
  </link>
  <joint name="z" type="prismatic">
    <parent link="world"/><child link="carriage"/><axis xyz="0 0 1"/>
    <origin xyz="0 0 0.25"/>
    <limit lower="-0.05" upper="0.05" effort="0" velocity="10"/>
  </joint>
  <joint name="planar" type="planar">
    <parent link="carriage"/><child link="body"/><axis xyz="0 0 1"/>
  </joint>
</robot>
