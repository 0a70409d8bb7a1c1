<mujoco model="spot_stroke_150mm">
  <compiler angle="radian"/>

  <option timestep="0.005" integrator="implicitfast" iterations="4" ls_iterations="8"/>

  <size nkey="1"/>

  <visual>
    <global offwidth="1280" offheight="720"/>
  </visual>

  <asset>
    <texture type="skybox" colorspace="auto" name="skybox" builtin="gradient" rgb1="0.55 0.7 0.9" rgb2="0.15 0.25 0.4" width="512" height="3072"/>
    <texture type="2d" colorspace="auto" name="grid" builtin="checker" mark="edge" rgb1="0.62 0.6 0.55" rgb2="0.48 0.46 0.42" markrgb="0.85 0.85 0.8" width="300" height="300"/>
    <material name="grid" texture="grid" texuniform="true" reflectance="0.1"/>
  </asset>

  <worldbody>
    <geom name="floor" size="0 0 0.05" type="plane" contype="0" material="grid"/>
    <light name="sun" pos="0 0 4" type="directional"/>
    <body name="body">
      <inertial pos="0.0064 0 0.0009" mass="32.86" diaginertia="0.13144 0.13144 0.13144"/>
      <joint name="root" type="free"/>
      <geom name="body_box" size="0.425 0.12 0.09" type="box" conaffinity="0" friction="0.3"/>
      <site name="imu"/>
      <camera name="track" quat="0.827547 0.561397 0 0" pos="0 -2.5 1" mode="trackcom"/>
      <body name="fl_hip" pos="0.29785 0.055 0">
        <inertial pos="-0.0054 0.0128 0" mass="1.68" diaginertia="0.00227 0.00211 0.00181"/>
        <joint name="fl_hx" range="-0.785398 0.785398" actuatorfrcrange="-45 45" armature="0.1" damping="2" frictionloss="0.2" axis="1 0 0"/>
        <body name="fl_uleg" pos="0 0.110945 0">
          <inertial pos="0.0051 -0.0024 -0.121" mass="2.34" diaginertia="0.02756 0.02735 0.00285"/>
          <joint name="fl_hy" range="-0.898845 2.29511" actuatorfrcrange="-45 45" armature="0.1" damping="2" frictionloss="0.2" axis="0 1 0"/>
          <geom name="fl_thigh" size="0.04 0.120737" pos="0.0125 0 -0.16025" quat="0.999243 0 -0.0389129 0" type="capsule" conaffinity="0" friction="0.3"/>
          <body name="fl_lleg" pos="0.025 0 -0.3205">
            <inertial pos="0.0023 0 -0.18" mass="0.85" diaginertia="0.00405 0.004 0.00015"/>
            <joint name="fl_kn" range="-2.7929 -0.254801" actuatorfrcrange="-115 115" armature="0.1" damping="2" frictionloss="0.2" axis="0 1 0"/>
            <geom name="fl_shank" size="0.025 0.11275" pos="0 0 -0.15275" type="capsule" conaffinity="0" friction="0.3"/>
            <body name="fl_foot" pos="0 0 -0.3365">
              <inertial pos="0 0 0" mass="0.1" diaginertia="5.184e-05 5.184e-05 5.184e-05"/>
              <joint name="fl_ext" type="slide" range="0 0.15" actuatorfrcrange="-500 500" armature="1" axis="0 0 -1"/>
              <geom name="fl_foot" size="0.036" conaffinity="0" friction="0.3"/>
              <geom name="fl_rod" size="0.015 0.083" pos="0 0 0.098" type="capsule" conaffinity="0" friction="0.3"/>
              <site name="fl_foot_site" size="0.036"/>
            </body>
          </body>
        </body>
      </body>
      <body name="fr_hip" pos="0.29785 -0.055 0">
        <inertial pos="-0.0054 -0.0128 0" mass="1.68" diaginertia="0.00227 0.00211 0.00181"/>
        <joint name="fr_hx" range="-0.785398 0.785398" actuatorfrcrange="-45 45" armature="0.1" damping="2" frictionloss="0.2" axis="1 0 0"/>
        <body name="fr_uleg" pos="0 -0.110945 0">
          <inertial pos="0.0051 0.0024 -0.121" mass="2.34" diaginertia="0.02756 0.02735 0.00285"/>
          <joint name="fr_hy" range="-0.898845 2.24506" actuatorfrcrange="-45 45" armature="0.1" damping="2" frictionloss="0.2" axis="0 1 0"/>
          <geom name="fr_thigh" size="0.04 0.120737" pos="0.0125 0 -0.16025" quat="0.999243 0 -0.0389129 0" type="capsule" conaffinity="0" friction="0.3"/>
          <body name="fr_lleg" pos="0.025 0 -0.3205">
            <inertial pos="0.0023 0 -0.18" mass="0.85" diaginertia="0.00405 0.004 0.00015"/>
            <joint name="fr_kn" range="-2.7929 -0.254801" actuatorfrcrange="-115 115" armature="0.1" damping="2" frictionloss="0.2" axis="0 1 0"/>
            <geom name="fr_shank" size="0.025 0.11275" pos="0 0 -0.15275" type="capsule" conaffinity="0" friction="0.3"/>
            <body name="fr_foot" pos="0 0 -0.3365">
              <inertial pos="0 0 0" mass="0.1" diaginertia="5.184e-05 5.184e-05 5.184e-05"/>
              <joint name="fr_ext" type="slide" range="0 0.15" actuatorfrcrange="-500 500" armature="1" axis="0 0 -1"/>
              <geom name="fr_foot" size="0.036" conaffinity="0" friction="0.3"/>
              <geom name="fr_rod" size="0.015 0.083" pos="0 0 0.098" type="capsule" conaffinity="0" friction="0.3"/>
              <site name="fr_foot_site" size="0.036"/>
            </body>
          </body>
        </body>
      </body>
      <body name="hl_hip" pos="-0.29785 0.055 0">
        <inertial pos="-0.0054 0.0128 0" mass="1.68" diaginertia="0.00227 0.00211 0.00181"/>
        <joint name="hl_hx" range="-0.785398 0.785398" actuatorfrcrange="-45 45" armature="0.1" damping="2" frictionloss="0.2" axis="1 0 0"/>
        <body name="hl_uleg" pos="0 0.110945 0">
          <inertial pos="0.0051 -0.0024 -0.121" mass="2.34" diaginertia="0.02756 0.02735 0.00285"/>
          <joint name="hl_hy" range="-0.898845 2.29511" actuatorfrcrange="-45 45" armature="0.1" damping="2" frictionloss="0.2" axis="0 1 0"/>
          <geom name="hl_thigh" size="0.04 0.120737" pos="0.0125 0 -0.16025" quat="0.999243 0 -0.0389129 0" type="capsule" conaffinity="0" friction="0.3"/>
          <body name="hl_lleg" pos="0.025 0 -0.3205">
            <inertial pos="0.0023 0 -0.18" mass="0.85" diaginertia="0.00405 0.004 0.00015"/>
            <joint name="hl_kn" range="-2.7929 -0.254801" actuatorfrcrange="-115 115" armature="0.1" damping="2" frictionloss="0.2" axis="0 1 0"/>
            <geom name="hl_shank" size="0.025 0.11275" pos="0 0 -0.15275" type="capsule" conaffinity="0" friction="0.3"/>
            <body name="hl_foot" pos="0 0 -0.3365">
              <inertial pos="0 0 0" mass="0.1" diaginertia="5.184e-05 5.184e-05 5.184e-05"/>
              <joint name="hl_ext" type="slide" range="0 0.15" actuatorfrcrange="-500 500" armature="1" axis="0 0 -1"/>
              <geom name="hl_foot" size="0.036" conaffinity="0" friction="0.3"/>
              <geom name="hl_rod" size="0.015 0.083" pos="0 0 0.098" type="capsule" conaffinity="0" friction="0.3"/>
              <site name="hl_foot_site" size="0.036"/>
            </body>
          </body>
        </body>
      </body>
      <body name="hr_hip" pos="-0.29785 -0.055 0">
        <inertial pos="-0.0054 -0.0128 0" mass="1.68" diaginertia="0.00227 0.00211 0.00181"/>
        <joint name="hr_hx" range="-0.785398 0.785398" actuatorfrcrange="-45 45" armature="0.1" damping="2" frictionloss="0.2" axis="1 0 0"/>
        <body name="hr_uleg" pos="0 -0.110945 0">
          <inertial pos="0.0051 0.0024 -0.121" mass="2.34" diaginertia="0.02756 0.02735 0.00285"/>
          <joint name="hr_hy" range="-0.898845 2.24506" actuatorfrcrange="-45 45" armature="0.1" damping="2" frictionloss="0.2" axis="0 1 0"/>
          <geom name="hr_thigh" size="0.04 0.120737" pos="0.0125 0 -0.16025" quat="0.999243 0 -0.0389129 0" type="capsule" conaffinity="0" friction="0.3"/>
          <body name="hr_lleg" pos="0.025 0 -0.3205">
            <inertial pos="0.0023 0 -0.18" mass="0.85" diaginertia="0.00405 0.004 0.00015"/>
            <joint name="hr_kn" range="-2.7929 -0.254801" actuatorfrcrange="-115 115" armature="0.1" damping="2" frictionloss="0.2" axis="0 1 0"/>
            <geom name="hr_shank" size="0.025 0.11275" pos="0 0 -0.15275" type="capsule" conaffinity="0" friction="0.3"/>
            <body name="hr_foot" pos="0 0 -0.3365">
              <inertial pos="0 0 0" mass="0.1" diaginertia="5.184e-05 5.184e-05 5.184e-05"/>
              <joint name="hr_ext" type="slide" range="0 0.15" actuatorfrcrange="-500 500" armature="1" axis="0 0 -1"/>
              <geom name="hr_foot" size="0.036" conaffinity="0" friction="0.3"/>
              <geom name="hr_rod" size="0.015 0.083" pos="0 0 0.098" type="capsule" conaffinity="0" friction="0.3"/>
              <site name="hr_foot_site" size="0.036"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <general name="fl_hx" joint="fl_hx" ctrlrange="-0.785398 0.785398" ctrllimited="true" forcelimited="true" forcerange="-45 45" input="pos" biastype="affine" gainprm="400" biasprm="0 -400 -20"/>
    <general name="fl_hy" joint="fl_hy" ctrlrange="-0.898845 2.29511" ctrllimited="true" forcelimited="true" forcerange="-45 45" input="pos" biastype="affine" gainprm="400" biasprm="0 -400 -20"/>
    <general name="fl_kn" joint="fl_kn" ctrlrange="-2.7929 -0.254801" ctrllimited="true" forcelimited="true" forcerange="-115 115" input="pos" biastype="affine" gainprm="400" biasprm="0 -400 -20"/>
    <general name="fl_ext" joint="fl_ext" ctrlrange="0 0.15" ctrllimited="true" forcelimited="true" forcerange="-500 500" input="pos" biastype="affine" gainprm="6000" biasprm="0 -6000 -150"/>
    <general name="fr_hx" joint="fr_hx" ctrlrange="-0.785398 0.785398" ctrllimited="true" forcelimited="true" forcerange="-45 45" input="pos" biastype="affine" gainprm="400" biasprm="0 -400 -20"/>
    <general name="fr_hy" joint="fr_hy" ctrlrange="-0.898845 2.24506" ctrllimited="true" forcelimited="true" forcerange="-45 45" input="pos" biastype="affine" gainprm="400" biasprm="0 -400 -20"/>
    <general name="fr_kn" joint="fr_kn" ctrlrange="-2.7929 -0.254801" ctrllimited="true" forcelimited="true" forcerange="-115 115" input="pos" biastype="affine" gainprm="400" biasprm="0 -400 -20"/>
    <general name="fr_ext" joint="fr_ext" ctrlrange="0 0.15" ctrllimited="true" forcelimited="true" forcerange="-500 500" input="pos" biastype="affine" gainprm="6000" biasprm="0 -6000 -150"/>
    <general name="hl_hx" joint="hl_hx" ctrlrange="-0.785398 0.785398" ctrllimited="true" forcelimited="true" forcerange="-45 45" input="pos" biastype="affine" gainprm="400" biasprm="0 -400 -20"/>
    <general name="hl_hy" joint="hl_hy" ctrlrange="-0.898845 2.29511" ctrllimited="true" forcelimited="true" forcerange="-45 45" input="pos" biastype="affine" gainprm="400" biasprm="0 -400 -20"/>
    <general name="hl_kn" joint="hl_kn" ctrlrange="-2.7929 -0.254801" ctrllimited="true" forcelimited="true" forcerange="-115 115" input="pos" biastype="affine" gainprm="400" biasprm="0 -400 -20"/>
    <general name="hl_ext" joint="hl_ext" ctrlrange="0 0.15" ctrllimited="true" forcelimited="true" forcerange="-500 500" input="pos" biastype="affine" gainprm="6000" biasprm="0 -6000 -150"/>
    <general name="hr_hx" joint="hr_hx" ctrlrange="-0.785398 0.785398" ctrllimited="true" forcelimited="true" forcerange="-45 45" input="pos" biastype="affine" gainprm="400" biasprm="0 -400 -20"/>
    <general name="hr_hy" joint="hr_hy" ctrlrange="-0.898845 2.24506" ctrllimited="true" forcelimited="true" forcerange="-45 45" input="pos" biastype="affine" gainprm="400" biasprm="0 -400 -20"/>
    <general name="hr_kn" joint="hr_kn" ctrlrange="-2.7929 -0.254801" ctrllimited="true" forcelimited="true" forcerange="-115 115" input="pos" biastype="affine" gainprm="400" biasprm="0 -400 -20"/>
    <general name="hr_ext" joint="hr_ext" ctrlrange="0 0.15" ctrllimited="true" forcelimited="true" forcerange="-500 500" input="pos" biastype="affine" gainprm="6000" biasprm="0 -6000 -150"/>
  </actuator>

  <sensor>
    <framequat objtype="site" objname="imu" name="base_quat"/>
    <gyro site="imu" name="base_gyro"/>
    <accelerometer site="imu" name="base_accel"/>
    <velocimeter site="imu" name="base_linvel"/>
    <framelinvel objtype="site" objname="imu" name="base_global_linvel"/>
    <framepos objtype="site" objname="fl_foot_site" name="fl_foot_pos"/>
    <framepos objtype="site" objname="fr_foot_site" name="fr_foot_pos"/>
    <framepos objtype="site" objname="hl_foot_site" name="hl_foot_pos"/>
    <framepos objtype="site" objname="hr_foot_site" name="hr_foot_pos"/>

    <actuatorfrc actuator="fl_hx" name="fl_hx_force"/>

    <actuatorfrc actuator="fl_hy" name="fl_hy_force"/>

    <actuatorfrc actuator="fl_kn" name="fl_kn_force"/>

    <actuatorfrc actuator="fl_ext" name="fl_ext_force"/>

    <actuatorfrc actuator="fr_hx" name="fr_hx_force"/>

    <actuatorfrc actuator="fr_hy" name="fr_hy_force"/>

    <actuatorfrc actuator="fr_kn" name="fr_kn_force"/>

    <actuatorfrc actuator="fr_ext" name="fr_ext_force"/>

    <actuatorfrc actuator="hl_hx" name="hl_hx_force"/>

    <actuatorfrc actuator="hl_hy" name="hl_hy_force"/>

    <actuatorfrc actuator="hl_kn" name="hl_kn_force"/>

    <actuatorfrc actuator="hl_ext" name="hl_ext_force"/>

    <actuatorfrc actuator="hr_hx" name="hr_hx_force"/>

    <actuatorfrc actuator="hr_hy" name="hr_hy_force"/>

    <actuatorfrc actuator="hr_kn" name="hr_kn_force"/>

    <actuatorfrc actuator="hr_ext" name="hr_ext_force"/>
  </sensor>

  <keyframe>
    <key name="home" qpos="0 0 0.5 1 0 0 0 0 1.12448 -1.86726 0.075 0 1.12448 -1.86726 0.075 0 1.12448 -1.86726 0.075 0 1.12448 -1.86726 0.075" ctrl="0 1.12448 -1.86726 0.075 0 1.12448 -1.86726 0.075 0 1.12448 -1.86726 0.075 0 1.12448 -1.86726 0.075"/>
  </keyframe>
</mujoco>
