<!--
  spherebot: a ball of radius r with three body-fixed torque actuators.

  The values below are placeholders with the paper's numbers; spherebot_mj.model
  overwrites every physical parameter (radius, mass, inertia, friction, contact
  softness, torque limits) from the scenario through MjSpec, so this file and a
  scenario never disagree. Units: m, kg, s, rad, N m.
-->
<mujoco model="spherebot">
  <compiler angle="radian" autolimits="true"/>

  <asset>
    <!-- Octant colouring so that rotation reads in video (a plain sphere shows none). -->
    <texture name="shell" type="cube" builtin="checker" width="128" height="128"
             rgb1="0.93 0.55 0.13" rgb2="0.15 0.3 0.6" mark="edge" markrgb="1 1 1"/>
    <material name="shell" texture="shell" specular="0.2" shininess="0.3"/>
  </asset>

  <worldbody>
    <body name="spherebot" pos="0 0 0.4">
      <freejoint name="root"/>
      <!-- Explicit inertia: the centre of mass is the geometric centre; principal axes = body axes. -->
      <inertial pos="0 0 0" mass="4.0" diaginertia="0.3 0.4 0.5"/>
      <geom name="shell" type="sphere" size="0.4" material="shell" condim="3"
            friction="1 0 0" solref="0.02 1" solimp="0.9 0.95 0.001 0.5 2"/>
      <site name="center" pos="0 0 0" size="0.01" group="5"/>
      <!-- Follows the ball's position, not its rotation. -->
      <camera name="track" mode="trackcom" pos="0 -5.5 3.2" xyaxes="1 0 0 0 0.5 0.866"/>
    </body>
  </worldbody>

  <actuator>
    <!-- Site transmission without refsite: the torque acts about the site's (body) axes. -->
    <motor name="torque_x" site="center" gear="0 0 0 1 0 0"/>
    <motor name="torque_y" site="center" gear="0 0 0 0 1 0"/>
    <motor name="torque_z" site="center" gear="0 0 0 0 0 1"/>
  </actuator>
</mujoco>
