<?xml version="1.0"?>
<!--
  Spot with an optional prismatic joint between knee and foot of each leg.

  This file and leg.xacro are the one place where morphbench keeps Spot's geometry, masses and
  joint limits. Numbers come from ../shared/reference/spot.md: kinematics and joint ranges from
  Boston Dynamics' public spot_description URDF, masses and inertias from MuJoCo Menagerie's Spot.
  Lengths in metres, angles in radians, masses in kilograms, efforts in N·m (revolute) or N (slide).

  Arguments
    stroke            prismatic stroke [m]; 0 means no prismatic joint at all (12 actuated joints),
                      > 0 adds a slide joint along each lower leg with range [0, stroke] (16 joints)
    foot_radius       radius of the sphere foot [m]
    actuator_mass     mass of each added linear actuator's stator [kg]; ignored when stroke = 0
    slide_force       force limit of each added linear actuator [N]; ignored when stroke = 0
    slider_mass       moving mass of each slide, rod and foot [kg]; ignored when stroke = 0
-->
<robot name="spot" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="stroke" default="0.0"/>
  <xacro:arg name="foot_radius" default="0.036"/>
  <xacro:arg name="actuator_mass" default="0.5"/>
  <xacro:arg name="slide_force" default="500.0"/>
  <xacro:arg name="slider_mass" default="0.1"/>

  <xacro:property name="stroke" value="${float('$(arg stroke)')}"/>
  <xacro:property name="foot_radius" value="${float('$(arg foot_radius)')}"/>
  <xacro:property name="actuator_mass" value="${float('$(arg actuator_mass)')}"/>
  <xacro:property name="slide_effort" value="${float('$(arg slide_force)')}"/>

  <!-- Base: Menagerie's inertial, the simplified models' collision box. -->
  <xacro:property name="base_mass" value="32.86"/>
  <xacro:property name="base_box_size" value="0.85 0.24 0.18"/>

  <!-- Kinematics (front-left leg; mirrored in leg.xacro). -->
  <xacro:property name="hip_offset_x" value="0.29785"/>
  <xacro:property name="hip_offset_y" value="0.055"/>
  <xacro:property name="upper_leg_offset_y" value="0.110945"/>
  <xacro:property name="knee_offset_x" value="0.025"/>
  <xacro:property name="knee_offset_z" value="-0.3205"/>
  <xacro:property name="foot_offset_z" value="-0.3365"/>

  <!-- Joint ranges. One knee upper limit for all four legs (the URDF's differ by < 0.02 rad). -->
  <xacro:property name="hx_limit" value="0.785398"/>
  <xacro:property name="hy_lower" value="-0.898845"/>
  <xacro:property name="hy_upper_left" value="2.295108"/>
  <xacro:property name="hy_upper_right" value="2.24506"/>
  <xacro:property name="kn_lower" value="-2.7929"/>
  <xacro:property name="kn_upper" value="-0.254801"/>

  <!--
    Effort limits: 45 N·m at the hips and 115 N·m at the knee (Spot's published actuator limits;
    the real knee limit varies with angle through its linkage, a constant is used here).
    The added linear actuator's force limit is the slide_force argument (morphbench's default 500 N,
    about four times one leg's static share of the robot's weight).
    Velocity limits are documentation for URDF tools; MuJoCo does not enforce them.
  -->
  <xacro:property name="hip_effort" value="45"/>
  <xacro:property name="knee_effort" value="115"/>
  <xacro:property name="revolute_velocity" value="12"/>
  <xacro:property name="slide_velocity" value="1.5"/>

  <!-- Joint friction (frictionloss) and damping of the revolute joints: MuJoCo Playground's Spot
       XML, the one source the revolute drives follow (Menagerie's Spot has none). Actuators pay
       them, so they enter the CoT: see docs/model.md. The slide has no passive loss: no source
       gives one for a linear drive of its class, so it is zero rather than chosen. -->
  <xacro:property name="revolute_damping" value="2.0"/>
  <xacro:property name="revolute_friction" value="0.2"/>
  <xacro:property name="slide_damping" value="0.0"/>
  <xacro:property name="slide_friction" value="0.0"/>

  <!--
    The moving part of the prismatic joint: rod plus foot shell, carried by the foot link.
    The actuator's stator (actuator_mass) is lumped at the lower leg's centre of mass, so it adds
    mass but leaves that link's COM and rotational inertia about its COM unchanged.
  -->
  <xacro:property name="slider_mass" value="${float('$(arg slider_mass)')}"/>

  <!-- Collision radii of the capsule legs. -->
  <xacro:property name="upper_leg_radius" value="0.04"/>
  <xacro:property name="lower_leg_radius" value="0.025"/>
  <!-- The prismatic joint's rod (a 30 mm tube), thinner than the foot so that on flat ground only
       the foot touches. -->
  <xacro:property name="rod_radius" value="0.015"/>

  <xacro:include filename="leg.xacro"/>

  <!--
    MuJoCo's URDF extension (ignored by other URDF tools): keep the base as its own body so that
    morphbench can give it a free joint, and import collision geometry only.
  -->
  <mujoco>
    <compiler fusestatic="false" discardvisual="true"/>
  </mujoco>

  <link name="body">
    <inertial>
      <origin xyz="0.0064 0 0.0009" rpy="0 0 0"/>
      <mass value="${base_mass}"/>
      <inertia ixx="0.13144" ixy="0" ixz="0" iyy="0.13144" iyz="0" izz="0.13144"/>
    </inertial>
    <visual>
      <geometry><box size="${base_box_size}"/></geometry>
    </visual>
    <collision name="body_box">
      <geometry><box size="${base_box_size}"/></geometry>
    </collision>
  </link>

  <xacro:spot_leg prefix="fl" front="1" left="1"/>
  <xacro:spot_leg prefix="fr" front="1" left="-1"/>
  <xacro:spot_leg prefix="hl" front="-1" left="1"/>
  <xacro:spot_leg prefix="hr" front="-1" left="-1"/>
</robot>
