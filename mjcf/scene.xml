<!-- Balancing scene: floor, light, cameras (mjcf/world.xml), and the TWIP
     (mjcf/twip.xml) upright. -->
<mujoco model="twip_scene">
  <include file="twip.xml"/>
  <include file="world.xml"/>
  <!-- 1 ms physics step: five steps per 5 ms firmware tick. The motor current is
       integrated in closed form inside the step, so L/R = 0.27 ms does not limit
       it; scene_fast.xml trades accuracy for speed at 2.5 ms. docs/decisions.md
       gives the reasons and the measured step-size errors. -->
  <option timestep="0.001"/>
  <!-- The back-EMF's implicit part for this timestep, n^2 k_E k_M / R times the
       ramp factor 0.30277 (plugins/README.md); the motor plugin refuses a value
       that does not fit the timestep and names the one it needs. -->
  <default>
    <default class="twip_motor_joint">
      <joint damping="0.007214527829202833"/>
    </default>
  </default>
</mujoco>
