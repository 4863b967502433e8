<!-- The balancing scene at a 2.5 ms physics step (two per 5 ms firmware tick):
     over 500x real time for batch rollouts, at the cost of about 0.9 % of the
     peak current, 2 % of the tilt and 5 % of x at voltage steps against a
     fine-step reference (docs/validation.md, docs/decisions.md). -->
<mujoco model="twip_scene_fast">
  <include file="twip.xml"/>
  <include file="world.xml"/>
  <option timestep="0.0025"/>
  <!-- The back-EMF's implicit part for 2.5 ms (ramp factor 0.40471, plugins/README.md). -->
  <default>
    <default class="twip_motor_joint">
      <joint damping="0.009643533493733649"/>
    </default>
  </default>
</mujoco>
