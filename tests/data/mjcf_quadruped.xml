<!-- A floating quadruped written as MuJoCo's quadruped models are: a <freejoint> trunk, an
     abduction and a hip hinge in each hip body, a knee, point feet as sites, <default> classes
     per joint kind, a box trunk with an explicit mass, radians. -->
<mujoco model="mjcf_quadruped">
  <compiler angle="radian" inertiafromgeom="true" autolimits="true"/>
  <default>
    <geom type="capsule" size="0.025" density="800"/>
    <default class="abduction">
      <joint axis="1 0 0" range="-0.8 0.8" armature="0.01"/>
    </default>
    <default class="hip">
      <joint axis="0 1 0" range="-1.5 3.4" armature="0.01"/>
    </default>
    <default class="knee">
      <joint axis="0 1 0" range="-2.7 -0.9" armature="0.02"/>
    </default>
  </default>
  <worldbody>
    <body name="trunk" pos="0 0 0.45">
      <freejoint/>
      <geom type="box" size="0.19 0.05 0.06" mass="6.9"/>
      <body name="hip_fr" pos="0.19 -0.05 0">
        <joint name="abduct_fr" class="abduction"/>
        <joint name="hip_fr" class="hip" pos="0 -0.08 0"/>
        <geom fromto="0 -0.08 0 0 -0.08 -0.21"/>
        <body name="calf_fr" pos="0 -0.08 -0.21">
          <joint name="knee_fr" class="knee"/>
          <geom fromto="0 0 0 0 0 -0.21" size="0.018"/>
          <site name="foot_fr" pos="0 0 -0.21"/>
        </body>
      </body>
      <body name="hip_fl" pos="0.19 0.05 0">
        <joint name="abduct_fl" class="abduction"/>
        <joint name="hip_fl" class="hip" pos="0 0.08 0"/>
        <geom fromto="0 0.08 0 0 0.08 -0.21"/>
        <body name="calf_fl" pos="0 0.08 -0.21">
          <joint name="knee_fl" class="knee"/>
          <geom fromto="0 0 0 0 0 -0.21" size="0.018"/>
          <site name="foot_fl" pos="0 0 -0.21"/>
        </body>
      </body>
      <body name="hip_rr" pos="-0.19 -0.05 0">
        <joint name="abduct_rr" class="abduction"/>
        <joint name="hip_rr" class="hip" pos="0 -0.08 0"/>
        <geom fromto="0 -0.08 0 0 -0.08 -0.21"/>
        <body name="calf_rr" pos="0 -0.08 -0.21">
          <joint name="knee_rr" class="knee"/>
          <geom fromto="0 0 0 0 0 -0.21" size="0.018"/>
          <site name="foot_rr" pos="0 0 -0.21"/>
        </body>
      </body>
      <body name="hip_rl" pos="-0.19 0.05 0">
        <joint name="abduct_rl" class="abduction"/>
        <joint name="hip_rl" class="hip" pos="0 0.08 0"/>
        <geom fromto="0 0.08 0 0 0.08 -0.21"/>
        <body name="calf_rl" pos="0 0.08 -0.21">
          <joint name="knee_rl" class="knee"/>
          <geom fromto="0 0 0 0 0 -0.21" size="0.018"/>
          <site name="foot_rl" pos="0 0 -0.21"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
