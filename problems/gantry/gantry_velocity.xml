<!-- Seed 000's gantry, velocity-commanded as in the original: a 1 kg cart on a fixed 100 kg slide bar. -->
<mujoco model="gantry_velocity">
  <option timestep="0.001" integrator="implicitfast"/>
  <visual><global offwidth="640" offheight="480"/></visual>
  <worldbody>
    <light pos="0 -3 4" dir="0 0.6 -0.8"/>
    <geom name="floor" type="plane" size="20 3 0.1" rgba="0.9 0.9 0.9 1" contype="0" conaffinity="0"/>
    <!-- the slide bar is welded to the world: it carries the joint and never moves -->
    <body name="slide_bar" pos="0 0 0.5">
      <geom name="slide_bar" type="box" size="16 0.05 0.05" mass="100" rgba="0.4 0.4 0.45 1" contype="0" conaffinity="0"/>
      <body name="cart" pos="0 0 0.1">
        <joint name="slider_to_cart" type="slide" axis="1 0 0" range="-15 15" limited="true" damping="0" frictionloss="0"/>
        <geom name="cart" type="box" size="0.25 0.25 0.05" mass="1" rgba="0.85 0.35 0.1 1" contype="0" conaffinity="0"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <!-- a stiff velocity servo: the command is the cart velocity, limited to +-10 -->
    <velocity name="slider_to_cart/velocity" joint="slider_to_cart" kv="200" ctrllimited="true" ctrlrange="-10 10"/>
  </actuator>
</mujoco>
