<!--
  maker_convention.xml: a third kid-size humanoid, written the way robot makers write their models
  (not the way capstep's canonical leg is laid out), to check that the harness takes a model as its
  maker describes it given only --model and --leg-joints:
    capstep_sim --model maker_convention.xml --leg-joints l_hip_yaw l_hip_roll l_hip_pitch l_knee
      l_ank_pitch l_ank_roll r_hip_yaw r_hip_roll r_hip_pitch r_knee r_ank_pitch r_ank_roll
  Conventions of makers' models, on purpose:
  - Mirrored axes: the right leg's hip yaw turns about -z, its hip roll about -x, its pitch joints
    (hip pitch, knee, ankle pitch) about -y; the left ankle roll about -x. 6 of the 12 axes are
    negative.
  - Anchors where the servos sit, along the axes: hip yaw 20 mm above the hip centre, hip roll
    22 mm behind it, hip pitch 19 mm outward along the pitch axis, knee 15 mm and ankle pitch
    12 mm along the pitch axis, ankle roll 25 mm ahead of the ankle centre.
  - The left hip roll axis passes 3 mm outward of the hip yaw axis: the left hip axes miss each
    other by 3 mm, beyond the closed-form leg's 1 mm, so the walker models the legs from their
    axes and solves them with the numeric IK.
  - Joint ranges in each servo's own sense: the right pitch joints' ranges are mirrored.
  - Servo zero offsets (joint ref): the left knee reads 0.1 rad and the right hip pitch -0.05 rad
    at the straight zero pose the bodies are written in.
  - The hips 30 mm below and 5 mm ahead of the torso origin, 0.052 m either side.
  Dimensions unlike darwin_class.xml and other_humanoid.xml: thigh 0.128 m, shin 0.122 m, ankle
  to sole 0.038 m, box soles 0.13 x 0.078 m centred 5 mm ahead of the ankle and 3 mm outward;
  about 3.4 kg (torso with arms and head 1.56 kg, each leg 0.91 kg), 0.62 m tall.
  Servos (XL430-like position servos at a raised P gain): kp 21 N*m/rad, forcerange +-5 N*m,
  damping 0.35, armature 0.004, frictionloss 0.03.
-->
<mujoco model="maker_convention">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="Euler" cone="pyramidal"/>
  <size njmax="500" nconmax="100"/>

  <default>
    <joint damping="0.35" armature="0.004" frictionloss="0.03" limited="true"/>
    <position kp="21" forcelimited="true" forcerange="-5 5" ctrllimited="true" ctrlrange="-2.8 2.8"/>
    <geom contype="2" conaffinity="1" condim="3" friction="1 0.005 0.0001" rgba="0.8 0.5 0.2 1"/>
    <default class="foot">
      <geom contype="4" conaffinity="5" friction="1 0.005 0.0001" rgba="0.15 0.15 0.15 1"/>
    </default>
  </default>

  <worldbody>
    <geom name="floor" type="plane" size="20 20 0.1" contype="1" conaffinity="1" rgba="0.8 0.8 0.8 1"/>
    <body name="body_link" pos="0 0 0.34">
      <freejoint name="world_joint"/>
      <inertial pos="-0.008 0 0.09" mass="1.56" diaginertia="0.0110 0.0090 0.0050"/>
      <geom name="body_box" type="box" pos="0 0 0.08" size="0.05 0.075 0.07"/>
      <geom name="head_ball" type="sphere" pos="0 0 0.205" size="0.05"/>
      <geom name="l_arm_geom" type="capsule" fromto="0 0.1 0.13 0 0.1 -0.02" size="0.02"/>
      <geom name="r_arm_geom" type="capsule" fromto="0 -0.1 0.13 0 -0.1 -0.02" size="0.02"/>
      <site name="imu_link" pos="-0.01 0 0.05" size="0.01"/>

      <body name="l_hip_yaw_link" pos="0.005 0.052 -0.03">
        <joint name="l_hip_yaw" pos="0 0 0.02" axis="0 0 1" range="-1.2 1.2"/>
        <inertial pos="0 0 0.015" mass="0.05" diaginertia="2e-5 2e-5 2e-5"/>
        <body name="l_hip_roll_link" pos="0 0 0">
          <joint name="l_hip_roll" pos="-0.022 0.003 0" axis="1 0 0" range="-1.0 1.0"/>
          <inertial pos="-0.01 0 -0.005" mass="0.20" diaginertia="8e-5 1.5e-4 1.4e-4"/>
          <body name="l_thigh_link" pos="0 0 0">
            <joint name="l_hip_pitch" pos="0 0.019 0" axis="0 1 0" range="-1.8 1.3"/>
            <inertial pos="0.003 0.004 -0.06" mass="0.22" diaginertia="3.2e-4 3.0e-4 8e-5"/>
            <geom type="box" pos="0 0 -0.064" size="0.02 0.025 0.05"/>
            <body name="l_shin_link" pos="0 0 -0.128">
              <joint name="l_knee" pos="0 0.015 0" axis="0 1 0" range="-0.1 2.4" ref="0.1"/>
              <inertial pos="0 0 -0.055" mass="0.12" diaginertia="1.8e-4 1.7e-4 5e-5"/>
              <geom type="box" pos="0 0 -0.061" size="0.018 0.022 0.048"/>
              <body name="l_ank_pitch_link" pos="0 0 -0.122">
                <joint name="l_ank_pitch" pos="0 0.012 0" axis="0 1 0" range="-1.4 1.4"/>
                <inertial pos="0 0 0.005" mass="0.20" diaginertia="8e-5 1.5e-4 1.4e-4"/>
                <body name="l_foot_link" pos="0 0 0">
                  <joint name="l_ank_roll" pos="0.025 0 0" axis="-1 0 0" range="-1.0 1.0"/>
                  <inertial pos="0.005 0.003 -0.03" mass="0.12" diaginertia="6e-5 1.5e-4 2e-4"/>
                  <geom name="l_sole" class="foot" type="box" pos="0.005 0.003 -0.034" size="0.065 0.039 0.004"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <body name="r_hip_yaw_link" pos="0.005 -0.052 -0.03">
        <joint name="r_hip_yaw" pos="0 0 0.02" axis="0 0 -1" range="-1.2 1.2"/>
        <inertial pos="0 0 0.015" mass="0.05" diaginertia="2e-5 2e-5 2e-5"/>
        <body name="r_hip_roll_link" pos="0 0 0">
          <joint name="r_hip_roll" pos="-0.022 0 0" axis="-1 0 0" range="-1.0 1.0"/>
          <inertial pos="-0.01 0 -0.005" mass="0.20" diaginertia="8e-5 1.5e-4 1.4e-4"/>
          <body name="r_thigh_link" pos="0 0 0">
            <joint name="r_hip_pitch" pos="0 -0.019 0" axis="0 -1 0" range="-1.3 1.8" ref="-0.05"/>
            <inertial pos="0.003 -0.004 -0.06" mass="0.22" diaginertia="3.2e-4 3.0e-4 8e-5"/>
            <geom type="box" pos="0 0 -0.064" size="0.02 0.025 0.05"/>
            <body name="r_shin_link" pos="0 0 -0.128">
              <joint name="r_knee" pos="0 -0.015 0" axis="0 -1 0" range="-2.4 0.1"/>
              <inertial pos="0 0 -0.055" mass="0.12" diaginertia="1.8e-4 1.7e-4 5e-5"/>
              <geom type="box" pos="0 0 -0.061" size="0.018 0.022 0.048"/>
              <body name="r_ank_pitch_link" pos="0 0 -0.122">
                <joint name="r_ank_pitch" pos="0 -0.012 0" axis="0 -1 0" range="-1.4 1.4"/>
                <inertial pos="0 0 0.005" mass="0.20" diaginertia="8e-5 1.5e-4 1.4e-4"/>
                <body name="r_foot_link" pos="0 0 0">
                  <joint name="r_ank_roll" pos="0.025 0 0" axis="1 0 0" range="-1.0 1.0"/>
                  <inertial pos="0.005 -0.003 -0.03" mass="0.12" diaginertia="6e-5 1.5e-4 2e-4"/>
                  <geom name="r_sole" class="foot" type="box" pos="0.005 -0.003 -0.034" size="0.065 0.039 0.004"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="l_hip_yaw_act" joint="l_hip_yaw"/>
    <position name="l_hip_roll_act" joint="l_hip_roll"/>
    <position name="l_hip_pitch_act" joint="l_hip_pitch"/>
    <position name="l_knee_act" joint="l_knee"/>
    <position name="l_ank_pitch_act" joint="l_ank_pitch"/>
    <position name="l_ank_roll_act" joint="l_ank_roll"/>
    <position name="r_hip_yaw_act" joint="r_hip_yaw"/>
    <position name="r_hip_roll_act" joint="r_hip_roll"/>
    <position name="r_hip_pitch_act" joint="r_hip_pitch"/>
    <position name="r_knee_act" joint="r_knee"/>
    <position name="r_ank_pitch_act" joint="r_ank_pitch"/>
    <position name="r_ank_roll_act" joint="r_ank_roll"/>
  </actuator>

  <sensor>
    <gyro name="imu_gyro" site="imu_link"/>
    <accelerometer name="imu_acc" site="imu_link"/>
    <framequat name="imu_quat" objtype="site" objname="imu_link"/>
  </sensor>
</mujoco>
