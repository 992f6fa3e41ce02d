<!--
  other_humanoid.xml: a second humanoid with the same leg layout as darwin_class.xml but other
  dimensions, masses, servos and joint names, to check that the harness (and later the walker)
  drives any such robot given only its --leg-joints names:
    capstep_sim --model other_humanoid.xml --leg-joints LeftHipYaw LeftHipRoll LeftHipPitch
      LeftKnee LeftAnklePitch LeftAnkleRoll RightHipYaw RightHipRoll RightHipPitch RightKnee
      RightAnklePitch RightAnkleRoll
  Hip joints 0.045 m either side, thigh 0.11 m, shin 0.105 m (unequal on purpose), ankle to
  sole 0.04 m, soles 8 mm ahead of the ankle and 4 mm outward; about 4.3 kg and 0.54 m tall.
  Heavier servos (XM430-like): kp 30 N*m/rad, forcerange +-4 N*m, damping 0.5, armature 0.005.
  The arms hang on actuated shoulder joints and the head on a neck joint: non-leg joints, which the
  harness holds at their initial positions.
-->
<mujoco model="other_humanoid">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="Euler" cone="pyramidal"/>
  <size njmax="500" nconmax="100"/>

  <default>
    <joint damping="0.5" armature="0.005" frictionloss="0.04" limited="true"/>
    <position kp="30" forcelimited="true" forcerange="-4 4" ctrllimited="true" ctrlrange="-2.6 2.6"/>
    <geom contype="2" conaffinity="1" condim="3" friction="0.9 0.005 0.0001" rgba="0.3 0.5 0.7 1"/>
    <default class="foot">
      <geom contype="4" conaffinity="5" friction="0.9 0.005 0.0001" rgba="0.1 0.1 0.1 1"/>
    </default>
  </default>

  <worldbody>
    <geom name="ground" type="plane" size="20 20 0.1" contype="1" conaffinity="1"/>
    <body name="base_link" pos="0 0 0.3">
      <freejoint name="floating_base"/>
      <inertial pos="0.005 0 0.11" mass="1.90" diaginertia="0.0130 0.0105 0.0060"/>
      <geom name="chest" type="box" pos="0 0 0.10" size="0.05 0.07 0.075"/>
      <site name="imu_site" pos="0.01 0 0.05" size="0.01"/>
      <body name="neck" pos="0 0 0.185">
        <joint name="HeadYaw" axis="0 0 1" range="-1.5 1.5"/>
        <inertial pos="0 0 0.05" mass="0.20" diaginertia="2e-4 2e-4 2e-4"/>
        <geom name="skull" type="sphere" pos="0 0 0.05" size="0.05"/>
      </body>
      <body name="l_arm" pos="0 0.095 0.16">
        <joint name="LeftShoulderPitch" axis="0 1 0" range="-2 2"/>
        <inertial pos="0 0 -0.08" mass="0.25" diaginertia="5e-4 5e-4 5e-5"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.16" size="0.02"/>
      </body>
      <body name="r_arm" pos="0 -0.095 0.16">
        <joint name="RightShoulderPitch" axis="0 1 0" range="-2 2"/>
        <inertial pos="0 0 -0.08" mass="0.25" diaginertia="5e-4 5e-4 5e-5"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.16" size="0.02"/>
      </body>

      <body name="LPelvis" pos="0 0.045 0">
        <joint name="LeftHipYaw" axis="0 0 1" range="-1.0 1.0"/>
        <inertial pos="0 0 0.012" mass="0.040" diaginertia="2e-5 2e-5 2e-5"/>
        <body name="LHipBlock" pos="0 0 0">
          <joint name="LeftHipRoll" axis="1 0 0" range="-0.8 0.8"/>
          <inertial pos="0 0 -0.005" mass="0.210" diaginertia="9e-5 1.6e-4 1.5e-4"/>
          <body name="LUpperLeg" pos="0 0 0">
            <joint name="LeftHipPitch" axis="0 1 0" range="-1.8 1.2"/>
            <inertial pos="0.002 0 -0.050" mass="0.180" diaginertia="2.0e-4 1.9e-4 6e-5"/>
            <geom type="box" pos="0 0 -0.055" size="0.018 0.022 0.045"/>
            <body name="LLowerLeg" pos="0 0 -0.110">
              <joint name="LeftKnee" axis="0 1 0" range="-0.1 2.3"/>
              <inertial pos="0 0 -0.045" mass="0.100" diaginertia="1.3e-4 1.2e-4 4e-5"/>
              <geom type="box" pos="0 0 -0.0525" size="0.016 0.02 0.042"/>
              <body name="LAnkleBlock" pos="0 0 -0.105">
                <joint name="LeftAnklePitch" axis="0 1 0" range="-1.3 1.3"/>
                <inertial pos="0 0 0" mass="0.210" diaginertia="9e-5 1.6e-4 1.5e-4"/>
                <body name="LFoot" pos="0 0 0">
                  <joint name="LeftAnkleRoll" axis="1 0 0" range="-0.8 0.8"/>
                  <inertial pos="0.008 0.004 -0.030" mass="0.110" diaginertia="5e-5 1.1e-4 1.4e-4"/>
                  <geom name="LFootBox" class="foot" type="box" pos="0.008 0.004 -0.035" size="0.06 0.038 0.005"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <body name="RPelvis" pos="0 -0.045 0">
        <joint name="RightHipYaw" axis="0 0 1" range="-1.0 1.0"/>
        <inertial pos="0 0 0.012" mass="0.040" diaginertia="2e-5 2e-5 2e-5"/>
        <body name="RHipBlock" pos="0 0 0">
          <joint name="RightHipRoll" axis="1 0 0" range="-0.8 0.8"/>
          <inertial pos="0 0 -0.005" mass="0.210" diaginertia="9e-5 1.6e-4 1.5e-4"/>
          <body name="RUpperLeg" pos="0 0 0">
            <joint name="RightHipPitch" axis="0 1 0" range="-1.8 1.2"/>
            <inertial pos="0.002 0 -0.050" mass="0.180" diaginertia="2.0e-4 1.9e-4 6e-5"/>
            <geom type="box" pos="0 0 -0.055" size="0.018 0.022 0.045"/>
            <body name="RLowerLeg" pos="0 0 -0.110">
              <joint name="RightKnee" axis="0 1 0" range="-0.1 2.3"/>
              <inertial pos="0 0 -0.045" mass="0.100" diaginertia="1.3e-4 1.2e-4 4e-5"/>
              <geom type="box" pos="0 0 -0.0525" size="0.016 0.02 0.042"/>
              <body name="RAnkleBlock" pos="0 0 -0.105">
                <joint name="RightAnklePitch" axis="0 1 0" range="-1.3 1.3"/>
                <inertial pos="0 0 0" mass="0.210" diaginertia="9e-5 1.6e-4 1.5e-4"/>
                <body name="RFoot" pos="0 0 0">
                  <joint name="RightAnkleRoll" axis="1 0 0" range="-0.8 0.8"/>
                  <inertial pos="0.008 -0.004 -0.030" mass="0.110" diaginertia="5e-5 1.1e-4 1.4e-4"/>
                  <geom name="RFootBox" class="foot" type="box" pos="0.008 -0.004 -0.035" size="0.06 0.038 0.005"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="LeftHipYaw_servo" joint="LeftHipYaw"/>
    <position name="LeftHipRoll_servo" joint="LeftHipRoll"/>
    <position name="LeftHipPitch_servo" joint="LeftHipPitch"/>
    <position name="LeftKnee_servo" joint="LeftKnee"/>
    <position name="LeftAnklePitch_servo" joint="LeftAnklePitch"/>
    <position name="LeftAnkleRoll_servo" joint="LeftAnkleRoll"/>
    <position name="RightHipYaw_servo" joint="RightHipYaw"/>
    <position name="RightHipRoll_servo" joint="RightHipRoll"/>
    <position name="RightHipPitch_servo" joint="RightHipPitch"/>
    <position name="RightKnee_servo" joint="RightKnee"/>
    <position name="RightAnklePitch_servo" joint="RightAnklePitch"/>
    <position name="RightAnkleRoll_servo" joint="RightAnkleRoll"/>
    <position name="HeadYaw_servo" joint="HeadYaw"/>
    <position name="LeftShoulderPitch_servo" joint="LeftShoulderPitch"/>
    <position name="RightShoulderPitch_servo" joint="RightShoulderPitch"/>
  </actuator>

  <sensor>
    <gyro name="gyro" site="imu_site"/>
    <accelerometer name="accelerometer" site="imu_site"/>
    <framequat name="orientation" objtype="site" objname="imu_site"/>
  </sensor>
</mujoco>
