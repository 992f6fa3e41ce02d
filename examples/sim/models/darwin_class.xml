<!--
  darwin_class.xml: a DARwIn-OP-class kid-size humanoid for capstep's simulation harness.
  Written for this project from published figures (no mesh, no third-party model):
    height ~0.45 m (sole to top of head, legs slightly bent), total mass ~2.9 kg;
    leg: hip joints 0.037 m either side of the pelvis centre, thigh 0.093 m, shin 0.093 m,
    ankle to sole 0.0335 m; torso ~0.98 kg; link masses close to the DARwIn-OP's public URDF.
  Frames: x forward, y left, z up. Each leg's hip yaw, roll and pitch axes meet in one point
  (the hip), its ankle pitch and roll axes in another (the ankle): the usual humanoid layout.
  Joint signs: pitch joints rotate about +y (positive = toes/shin backward, so a flexed knee is
  positive), roll joints about +x, yaw about +z.
  Servos: MX-28-like position actuators. kp 20 N*m/rad (the stall torque 2.5 N*m is reached at
  7 degrees of error, about what walking gaits use with a raised P gain), forcerange +-2.5 N*m,
  joint damping 0.43 N*m*s/rad (the motor's torque-speed slope: 2.5 N*m stall, 5.76 rad/s
  no-load), armature 0.0035 kg*m^2 (rotor inertia through the 193:1 gearbox), frictionloss
  0.03 N*m.
  Arms and head are fixed masses on the torso. Robot geoms collide only with the floor; the feet
  also collide with each other (a step that crosses the other foot is a real collision).
-->
<mujoco model="darwin_class">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="Euler" cone="pyramidal"/>
  <size njmax="500" nconmax="100"/>

  <default>
    <joint damping="0.43" armature="0.0035" frictionloss="0.03" limited="true"/>
    <position kp="20" forcelimited="true" forcerange="-2.5 2.5" ctrllimited="true" ctrlrange="-2.6 2.6"/>
    <geom contype="2" conaffinity="1" condim="3" friction="1 0.005 0.0001" rgba="0.7 0.7 0.75 1"/>
    <default class="foot">
      <geom contype="4" conaffinity="5" friction="1 0.005 0.0001" rgba="0.2 0.2 0.25 1"/>
    </default>
  </default>

  <worldbody>
    <geom name="floor" type="plane" size="20 20 0.1" contype="1" conaffinity="1" rgba="0.8 0.8 0.8 1"/>
    <body name="torso" pos="0 0 0.235">
      <freejoint name="root"/>
      <!-- torso + electronics + battery; arms and head lumped as fixed masses below -->
      <inertial pos="-0.005 0 0.095" mass="1.64" diaginertia="0.0080 0.0065 0.0040"/>
      <geom name="torso_box" type="box" pos="0 0 0.085" size="0.045 0.06 0.06"/>
      <geom name="head" type="sphere" pos="0 0 0.19" size="0.045"/>
      <geom name="l_arm" type="capsule" fromto="0 0.085 0.13 0 0.085 0.0" size="0.018"/>
      <geom name="r_arm" type="capsule" fromto="0 -0.085 0.13 0 -0.085 0.0" size="0.018"/>
      <site name="imu" pos="0 0 0.06" size="0.01"/>

      <!-- left leg -->
      <body name="l_hip_yaw_link" pos="0 0.037 0">
        <joint name="l_hip_yaw" axis="0 0 1" range="-1.2 1.2"/>
        <inertial pos="0 0 0.01" mass="0.027" diaginertia="1e-5 1e-5 1e-5"/>
        <body name="l_hip_roll_link" pos="0 0 0">
          <joint name="l_hip_roll" axis="1 0 0" range="-1.0 1.0"/>
          <inertial pos="0 0 0" mass="0.167" diaginertia="6e-5 1.2e-4 1.1e-4"/>
          <body name="l_thigh" pos="0 0 0">
            <joint name="l_hip_pitch" axis="0 1 0" range="-1.8 1.2"/>
            <inertial pos="0 0 -0.0465" mass="0.119" diaginertia="1.1e-4 1.0e-4 4e-5"/>
            <geom name="l_thigh_geom" type="capsule" fromto="0 0 -0.01 0 0 -0.083" size="0.02"/>
            <body name="l_shin" pos="0 0 -0.093">
              <joint name="l_knee" axis="0 1 0" range="-0.1 2.4"/>
              <inertial pos="0 0 -0.0465" mass="0.070" diaginertia="9e-5 8e-5 3e-5"/>
              <geom name="l_shin_geom" type="capsule" fromto="0 0 -0.01 0 0 -0.083" size="0.018"/>
              <body name="l_ankle_pitch_link" pos="0 0 -0.093">
                <joint name="l_ankle_pitch" axis="0 1 0" range="-1.4 1.4"/>
                <inertial pos="0 0 0" mass="0.167" diaginertia="6e-5 1.2e-4 1.1e-4"/>
                <body name="l_foot" pos="0 0 0">
                  <joint name="l_ankle_roll" axis="1 0 0" range="-1.0 1.0"/>
                  <inertial pos="0 0.005 -0.025" mass="0.079" diaginertia="3e-5 7e-5 9e-5"/>
                  <geom name="l_sole" class="foot" type="box" pos="0 0.005 -0.029" size="0.052 0.033 0.0045"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <!-- right leg (mirror) -->
      <body name="r_hip_yaw_link" pos="0 -0.037 0">
        <joint name="r_hip_yaw" axis="0 0 1" range="-1.2 1.2"/>
        <inertial pos="0 0 0.01" mass="0.027" diaginertia="1e-5 1e-5 1e-5"/>
        <body name="r_hip_roll_link" pos="0 0 0">
          <joint name="r_hip_roll" axis="1 0 0" range="-1.0 1.0"/>
          <inertial pos="0 0 0" mass="0.167" diaginertia="6e-5 1.2e-4 1.1e-4"/>
          <body name="r_thigh" pos="0 0 0">
            <joint name="r_hip_pitch" axis="0 1 0" range="-1.8 1.2"/>
            <inertial pos="0 0 -0.0465" mass="0.119" diaginertia="1.1e-4 1.0e-4 4e-5"/>
            <geom name="r_thigh_geom" type="capsule" fromto="0 0 -0.01 0 0 -0.083" size="0.02"/>
            <body name="r_shin" pos="0 0 -0.093">
              <joint name="r_knee" axis="0 1 0" range="-0.1 2.4"/>
              <inertial pos="0 0 -0.0465" mass="0.070" diaginertia="9e-5 8e-5 3e-5"/>
              <geom name="r_shin_geom" type="capsule" fromto="0 0 -0.01 0 0 -0.083" size="0.018"/>
              <body name="r_ankle_pitch_link" pos="0 0 -0.093">
                <joint name="r_ankle_pitch" axis="0 1 0" range="-1.4 1.4"/>
                <inertial pos="0 0 0" mass="0.167" diaginertia="6e-5 1.2e-4 1.1e-4"/>
                <body name="r_foot" pos="0 0 0">
                  <joint name="r_ankle_roll" axis="1 0 0" range="-1.0 1.0"/>
                  <inertial pos="0 -0.005 -0.025" mass="0.079" diaginertia="3e-5 7e-5 9e-5"/>
                  <geom name="r_sole" class="foot" type="box" pos="0 -0.005 -0.029" size="0.052 0.033 0.0045"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="l_hip_yaw" joint="l_hip_yaw"/>
    <position name="l_hip_roll" joint="l_hip_roll"/>
    <position name="l_hip_pitch" joint="l_hip_pitch"/>
    <position name="l_knee" joint="l_knee"/>
    <position name="l_ankle_pitch" joint="l_ankle_pitch"/>
    <position name="l_ankle_roll" joint="l_ankle_roll"/>
    <position name="r_hip_yaw" joint="r_hip_yaw"/>
    <position name="r_hip_roll" joint="r_hip_roll"/>
    <position name="r_hip_pitch" joint="r_hip_pitch"/>
    <position name="r_knee" joint="r_knee"/>
    <position name="r_ankle_pitch" joint="r_ankle_pitch"/>
    <position name="r_ankle_roll" joint="r_ankle_roll"/>
  </actuator>

  <sensor>
    <gyro name="imu_gyro" site="imu"/>
    <accelerometer name="imu_accel" site="imu"/>
    <framequat name="imu_quat" objtype="site" objname="imu"/>
  </sensor>
</mujoco>
