<!-- A user's own robot for tests/test_physics.py: other names, no sensors, no payload site. -->
<mujoco model="tiny_bot">
  <option timestep="0.0005" integrator="discrete" cone="elliptic" impratio="10"/>
  <worldbody>
    <geom name="ground" type="plane" size="0 0 0.05"/>
    <body name="chassis_link" pos="0 0 0.05">
      <freejoint name="world_float"/>
      <geom type="box" size="0.12 0.08 0.03" pos="-0.05 0 0.02" mass="3" contype="0" conaffinity="0"/>
      <body name="wl" pos="0 0.1 0">
        <joint name="wheel_L" type="hinge" axis="0 1 0" damping="0.001"/>
        <geom type="ellipsoid" size="0.05 0.01 0.05" mass="0.2" priority="1" friction="1 0.005 0.0001"/>
      </body>
      <body name="wr" pos="0 -0.1 0">
        <joint name="wheel_R" type="hinge" axis="0 1 0" damping="0.001"/>
        <geom type="ellipsoid" size="0.05 0.01 0.05" mass="0.2" priority="1" friction="1 0.005 0.0001"/>
      </body>
      <geom type="sphere" size="0.02" pos="-0.14 0 -0.03" mass="0.05" condim="1" priority="1"/>
    </body>
  </worldbody>
  <actuator>
    <velocity name="drive_L" joint="wheel_L" kv="0.5" forcerange="-1 1" ctrlrange="-30 30"/>
    <velocity name="drive_R" joint="wheel_R" kv="0.5" forcerange="-1 1" ctrlrange="-30 30"/>
  </actuator>
</mujoco>
