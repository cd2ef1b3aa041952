<!--
  warehouse_amr: a compact differential-drive logistics robot (tote carrier), two driven wheels
  and a passive rear ball caster. Every parameter, its source or reason, and the measurements
  behind the contact and solver choices are in README.md beside this file.

  Frames: the chassis body "base" has its origin at the axle midpoint (the paper's reference
  point (x, y), Section 2.2), x forward, z up, at wheel-axle height. Wheels spin about +y; a
  positive wheel speed drives the robot forward.
-->
<mujoco model="warehouse_amr">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="amr">
      <default class="wheel">
        <!-- ellipsoid "tyre": round in the wheel plane, one contact point (a cylinder touches at
             its two rim edges and scrubs when turning). priority 1: these settings win over the
             floor's. -->
        <geom type="ellipsoid" size="0.08 0.02 0.08" mass="1.5" friction="1.0 0.005 0.0001"
              condim="3" priority="1" rgba="0.15 0.15 0.15 1"/>
        <joint type="hinge" axis="0 1 0" damping="0.01" armature="0.002"/>
      </default>
      <default class="caster">
        <!-- frictionless ball caster: condim 1 (normal force only) with priority 1, so the floor's
             friction does not apply to it -->
        <geom type="sphere" size="0.04" mass="0.3" condim="1" priority="1" rgba="0.6 0.6 0.6 1"/>
      </default>
      <default class="motor">
        <!-- wheel velocity servo: torque = kv (ctrl - qvel), clamped to forcerange; ctrlrange is the
             wheel speed limit [rad/s] -->
        <velocity kv="5" forcerange="-6 6" ctrlrange="-20 20"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="base" pos="0 0 0.08" childclass="amr">
      <freejoint name="root"/>
      <!-- chassis shell: 0.60 x 0.45 x 0.18 m, centred 0.15 m behind the axle, 0.03 m ground clearance -->
      <geom name="chassis" type="box" size="0.30 0.225 0.09" pos="-0.15 0 0.04" mass="28"
            rgba="0.95 0.55 0.1 1" contype="0" conaffinity="0"/>
      <site name="base" pos="0 0 0" size="0.01"/>
      <site name="payload" pos="-0.15 0 0.13" size="0.01"/>

      <body name="left_wheel" pos="0 0.22 0">
        <joint name="left_wheel" class="wheel"/>
        <geom name="left_wheel" class="wheel"/>
      </body>
      <body name="right_wheel" pos="0 -0.22 0">
        <joint name="right_wheel" class="wheel"/>
        <geom name="right_wheel" class="wheel"/>
      </body>
      <geom name="caster" class="caster" pos="-0.42 0 -0.04"/>
    </body>
  </worldbody>

  <actuator>
    <velocity name="left_motor" joint="left_wheel" class="motor"/>
    <velocity name="right_motor" joint="right_wheel" class="motor"/>
  </actuator>

  <sensor>
    <framepos name="base_pos" objtype="site" objname="base"/>
    <framequat name="base_quat" objtype="site" objname="base"/>
    <velocimeter name="base_vel" site="base"/>
    <gyro name="base_gyro" site="base"/>
    <jointpos name="left_wheel_pos" joint="left_wheel"/>
    <jointpos name="right_wheel_pos" joint="right_wheel"/>
    <jointvel name="left_wheel_vel" joint="left_wheel"/>
    <jointvel name="right_wheel_vel" joint="right_wheel"/>
    <actuatorfrc name="left_torque" actuator="left_motor"/>
    <actuatorfrc name="right_torque" actuator="right_motor"/>
  </sensor>
</mujoco>
