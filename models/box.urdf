<?xml version="1.0"?>
<!-- Movable obstacle template: world -> planar joint (x, y, yaw) -> body. The body frame is at the
     centre of the prism; the joint's frame sits at the height where the body's floor contacts press
     into the floor by their equilibrium depth (station.py sets it). The prism's collision is lifted
     off the floor (it touches obstacles, robots and walls); the floor is touched only by small
     spheres under the footprint, one per quadrature point of the uniform-pressure patch (station.py
     adds them): with the height held by the joint their normal loads are equal and constant, so the
     floor friction is that of the patch. station.py sets the geometry (box, cylinder or convex
     polygon mesh), the mass and the inertia from the scene. Units: m, kg. -->
<robot name="obstacle" xmlns:drake="http://drake.mit.edu">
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
      <origin xyz="0 0 0.005"/>
      <geometry><box size="0.8 0.5 0.49"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="0.3"/>
        <drake:mu_static value="0.3"/>
      </drake:proximity_properties>
    </collision>
  </link>
  <joint name="planar" type="planar">
    <parent link="world"/><child link="body"/><axis xyz="0 0 1"/>
    <origin xyz="0 0 0.25"/>
  </joint>
</robot>
