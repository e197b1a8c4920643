<!-- A planar one-legged hopper written as MuJoCo's locomotion models are: the torso carries
     rootx and rootz (slides) and rooty (a hinge) in one body, a leg of three hinges, degrees,
     capsules by fromto, a joint default class with damping and armature, a floor plane, motors.
     The foot site is the task frame; the motion is planar, so the task is x,z. -->
<mujoco model="mjcf_hopper">
  <compiler angle="degree" inertiafromgeom="true"/>
  <option timestep="0.002"/>
  <default>
    <joint limited="true" armature="0.5" damping="1"/>
    <geom type="capsule" density="1000" friction="0.9"/>
    <default class="root">
      <joint limited="false" armature="0" damping="0"/>
    </default>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="20 20 0.1"/>
    <body name="torso" pos="0 0 1.25">
      <joint name="rootx" class="root" type="slide" axis="1 0 0"/>
      <joint name="rootz" class="root" type="slide" axis="0 0 1" ref="1.25"/>
      <joint name="rooty" class="root" type="hinge" axis="0 1 0"/>
      <geom name="torso_geom" fromto="0 0 0.2 0 0 -0.2" size="0.05"/>
      <body name="thigh" pos="0 0 -0.2">
        <joint name="thigh_joint" axis="0 -1 0" range="-150 0"/>
        <geom fromto="0 0 0 0 0 -0.45" size="0.05"/>
        <body name="leg" pos="0 0 -0.45">
          <joint name="leg_joint" axis="0 -1 0" range="-150 0"/>
          <geom fromto="0 0 0 0 0 -0.5" size="0.04"/>
          <body name="foot" pos="0.065 0 -0.5">
            <joint name="foot_joint" pos="-0.065 0 0" axis="0 -1 0" range="-45 45"/>
            <geom fromto="-0.13 0 0 0.26 0 0" size="0.06" friction="2"/>
            <site name="sole" pos="0.06 0 -0.06"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="thigh_joint" gear="200" ctrlrange="-1 1"/>
    <motor joint="leg_joint" gear="200" ctrlrange="-1 1"/>
    <motor joint="foot_joint" gear="200" ctrlrange="-1 1"/>
  </actuator>
</mujoco>
