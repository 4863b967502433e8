<!-- What every scene of the twin shares: the floor, light, cameras, the
     off-screen buffer, and the solver options other than the timestep. A scene
     includes this file and mjcf/twip.xml, and sets the timestep together with
     the motors' joint damping for it (class twip_motor_joint, plugins/README.md). -->
<mujoco model="twip_world">
  <option integrator="Euler" cone="elliptic" impratio="10" gravity="0 0 -9.81"/>
  <visual>
    <global offwidth="1280" offheight="720"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.75 0.75 0.72" rgb2="0.62 0.62 0.6"
             width="512" height="512"/>
    <material name="floor" texture="grid" texrepeat="20 20"/>
  </asset>
  <worldbody>
    <light name="sun" pos="0 0 3" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="5 5 0.1" material="floor" friction="1 0.005 0.0001"
          solref="0.005 1" solimp="0.95 0.99 0.0005"/>
    <camera name="side" pos="0 -1.0 0.12" xyaxes="1 0 0 0 0 1"/>
    <camera name="top" pos="0 0 3" xyaxes="1 0 0 0 1 0"/>
  </worldbody>
</mujoco>
