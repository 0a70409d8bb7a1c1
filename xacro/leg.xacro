<?xml version="1.0"?>
<!--
  One Spot leg: hip ab/adduction (hx), hip flexion (hy), knee (kn) and, when stroke > 0, a slide
  joint (ext) that pushes the foot out along the lower leg. Properties come from spot.urdf.xacro.

  front = 1 for front legs, -1 for hind legs (negates the hip's x offset)
  left  = 1 for left legs, -1 for right legs (negates the y offsets and the COMs' y)
-->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:macro name="spot_leg" params="prefix front left">
    <xacro:property name="hy_upper" value="${hy_upper_left if left == 1 else hy_upper_right}"/>
    <xacro:property name="upper_leg_length" value="${sqrt(knee_offset_x**2 + knee_offset_z**2)}"/>
    <!-- the shank capsule stops short of the foot sphere so that only the foot touches flat ground -->
    <xacro:property name="shank_top_z" value="-0.015"/>
    <xacro:property name="shank_bottom_z" value="${foot_offset_z + foot_radius + 0.01}"/>

    <link name="${prefix}_hip">
      <inertial>
        <origin xyz="-0.0054 ${left * 0.0128} 0" rpy="0 0 0"/>
        <mass value="1.68"/>
        <inertia ixx="0.00227" ixy="0" ixz="0" iyy="0.00211" iyz="0" izz="0.00181"/>
      </inertial>
    </link>
    <joint name="${prefix}_hx" type="revolute">
      <parent link="body"/>
      <child link="${prefix}_hip"/>
      <origin xyz="${front * hip_offset_x} ${left * hip_offset_y} 0" rpy="0 0 0"/>
      <axis xyz="1 0 0"/>
      <limit lower="${-hx_limit}" upper="${hx_limit}" effort="${hip_effort}" velocity="${revolute_velocity}"/>
      <dynamics damping="${revolute_damping}" friction="${revolute_friction}"/>
    </joint>

    <link name="${prefix}_uleg">
      <inertial>
        <origin xyz="0.0051 ${-left * 0.0024} -0.121" rpy="0 0 0"/>
        <mass value="2.34"/>
        <inertia ixx="0.02756" ixy="0" ixz="0" iyy="0.02735" iyz="0" izz="0.00285"/>
      </inertial>
      <visual>
        <origin xyz="${knee_offset_x / 2} 0 ${knee_offset_z / 2}" rpy="0 ${atan2(-knee_offset_x, -knee_offset_z)} 0"/>
        <geometry><cylinder radius="${upper_leg_radius}" length="${upper_leg_length}"/></geometry>
      </visual>
      <collision name="${prefix}_thigh">
        <origin xyz="${knee_offset_x / 2} 0 ${knee_offset_z / 2}" rpy="0 ${atan2(-knee_offset_x, -knee_offset_z)} 0"/>
        <geometry><cylinder radius="${upper_leg_radius}" length="${upper_leg_length}"/></geometry>
      </collision>
    </link>
    <joint name="${prefix}_hy" type="revolute">
      <parent link="${prefix}_hip"/>
      <child link="${prefix}_uleg"/>
      <origin xyz="0 ${left * upper_leg_offset_y} 0" rpy="0 0 0"/>
      <axis xyz="0 1 0"/>
      <limit lower="${hy_lower}" upper="${hy_upper}" effort="${hip_effort}" velocity="${revolute_velocity}"/>
      <dynamics damping="${revolute_damping}" friction="${revolute_friction}"/>
    </joint>

    <link name="${prefix}_lleg">
      <inertial>
        <origin xyz="0.0023 0 -0.180" rpy="0 0 0"/>
        <mass value="${0.35 + (actuator_mass if stroke > 0 else 0.0)}"/>
        <inertia ixx="0.00405" ixy="0" ixz="0" iyy="0.00400" iyz="0" izz="0.00015"/>
      </inertial>
      <visual>
        <origin xyz="0 0 ${(shank_top_z + shank_bottom_z) / 2}" rpy="0 0 0"/>
        <geometry><cylinder radius="${lower_leg_radius}" length="${shank_top_z - shank_bottom_z}"/></geometry>
      </visual>
      <collision name="${prefix}_shank">
        <origin xyz="0 0 ${(shank_top_z + shank_bottom_z) / 2}" rpy="0 0 0"/>
        <geometry><cylinder radius="${lower_leg_radius}" length="${shank_top_z - shank_bottom_z}"/></geometry>
      </collision>
      <xacro:if value="${stroke == 0}">
        <visual>
          <origin xyz="0 0 ${foot_offset_z}" rpy="0 0 0"/>
          <geometry><sphere radius="${foot_radius}"/></geometry>
        </visual>
        <collision name="${prefix}_foot">
          <origin xyz="0 0 ${foot_offset_z}" rpy="0 0 0"/>
          <geometry><sphere radius="${foot_radius}"/></geometry>
        </collision>
      </xacro:if>
    </link>
    <joint name="${prefix}_kn" type="revolute">
      <parent link="${prefix}_uleg"/>
      <child link="${prefix}_lleg"/>
      <origin xyz="${knee_offset_x} 0 ${knee_offset_z}" rpy="0 0 0"/>
      <axis xyz="0 1 0"/>
      <limit lower="${kn_lower}" upper="${kn_upper}" effort="${knee_effort}" velocity="${revolute_velocity}"/>
      <dynamics damping="${revolute_damping}" friction="${revolute_friction}"/>
    </joint>

    <xacro:if value="${stroke > 0}">
      <!-- The foot link's frame sits at the foot-sphere centre; the slide pushes it down the leg. -->
      <link name="${prefix}_foot">
        <inertial>
          <origin xyz="0 0 0" rpy="0 0 0"/>
          <mass value="${slider_mass}"/>
          <xacro:property name="slider_inertia" value="${0.4 * slider_mass * foot_radius**2}"/>
          <inertia ixx="${slider_inertia}" ixy="0" ixz="0" iyy="${slider_inertia}" iyz="0" izz="${slider_inertia}"/>
        </inertial>
        <visual>
          <geometry><sphere radius="${foot_radius}"/></geometry>
        </visual>
        <collision name="${prefix}_foot">
          <geometry><sphere radius="${foot_radius}"/></geometry>
        </collision>
        <!-- The rod: from the foot centre up the leg to where the shank's shape ends at full
             extension, so that no part of the extended leg passes through the terrain. -->
        <xacro:property name="rod_length" value="${stroke + (shank_bottom_z - foot_offset_z)}"/>
        <visual>
          <origin xyz="0 0 ${rod_length / 2}" rpy="0 0 0"/>
          <geometry><cylinder radius="${rod_radius}" length="${rod_length}"/></geometry>
        </visual>
        <collision name="${prefix}_rod">
          <origin xyz="0 0 ${rod_length / 2}" rpy="0 0 0"/>
          <geometry><cylinder radius="${rod_radius}" length="${rod_length}"/></geometry>
        </collision>
      </link>
      <joint name="${prefix}_ext" type="prismatic">
        <parent link="${prefix}_lleg"/>
        <child link="${prefix}_foot"/>
        <origin xyz="0 0 ${foot_offset_z}" rpy="0 0 0"/>
        <axis xyz="0 0 -1"/>
        <limit lower="0" upper="${stroke}" effort="${slide_effort}" velocity="${slide_velocity}"/>
        <dynamics damping="${slide_damping}" friction="${slide_friction}"/>
      </joint>
    </xacro:if>
  </xacro:macro>
</robot>
