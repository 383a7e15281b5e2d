<!-- The spherebot on a flat floor, with lights and named cameras. -->
<mujoco model="spherebot scene">
  <include file="spherebot.xml"/>

  <option timestep="0.001" integrator="RK4" cone="elliptic" impratio="100"/>

  <statistic center="0 0 0.4" extent="6"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global offwidth="1920" offheight="1080"/>
    <quality shadowsize="0" numslices="20" numstacks="10" offsamples="2"/>
  </visual>

  <asset>
    <texture name="grid" type="2d" builtin="checker" width="512" height="512"
             rgb1="0.82 0.84 0.86" rgb2="0.72 0.74 0.77" mark="edge" markrgb="0.35 0.35 0.4"/>
    <!-- A 2x2 checker per texture, the texture 2 m (texrepeat 1 with texuniform): 1 m squares,
         the edge mark (a darker line) every 2 m. tests/video/test_framing.py measures it. -->
    <material name="grid" texture="grid" texrepeat="1 1" texuniform="true" reflectance="0"/>
  </asset>

  <worldbody>
    <light name="sun" directional="true" pos="0 0 10" dir="0.3 0.2 -1" castshadow="false"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="grid" condim="3"
          friction="1 0 0" solref="0.02 1" solimp="0.9 0.95 0.001 0.5 2"/>
    <site name="target" type="cylinder" pos="0 0 0.001" size="0.25 0.001" rgba="0 0.62 0.45 1"
          group="3"/>
    <camera name="top" mode="fixed" pos="2 1.5 14" xyaxes="1 0 0 0 1 0"/>
    <camera name="overview" mode="targetbody" target="spherebot" pos="6 -8 6"/>
  </worldbody>
</mujoco>
