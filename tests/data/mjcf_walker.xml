<!-- A planar biped written as MuJoCo's locomotion models are: two slides and a hinge in the
     torso body, two legs of three hinges (thigh, leg, foot), one with a reference angle,
     radians, mass given per geom. The two feet are the task frames, each with task x,z. -->
<mujoco model="mjcf_walker">
  <compiler angle="radian" inertiafromgeom="true" autolimits="true"/>
  <default>
    <joint armature="0.01" damping="0.1" range="-2.6 0"/>
    <geom type="capsule" size="0.05"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="20 20 0.1"/>
    <body name="torso" pos="0 0 1.25">
      <joint name="rootz" type="slide" axis="0 0 1" range="-5 5"/>
      <joint name="rootx" type="slide" axis="1 0 0" range="-50 50"/>
      <joint name="rooty" type="hinge" axis="0 1 0" range="-3 3" pos="0 0 -0.1"/>
      <geom fromto="0 0 0.2 0 0 -0.2" mass="3.5"/>
      <body name="thigh_r" pos="0 -0.05 -0.2">
        <joint name="thigh_r" axis="0 -1 0" range="-2.6 0"/>
        <geom fromto="0 0 0 0 0 -0.45" mass="3.9"/>
        <body name="leg_r" pos="0 0 -0.45">
          <joint name="leg_r" axis="0 -1 0"/>
          <geom fromto="0 0 0 0 0 -0.5" size="0.04" mass="2.7"/>
          <body name="foot_r" pos="0 0 -0.5" euler="0 0.2 0">
            <joint name="foot_r" axis="0 -1 0" range="-0.8 0.8" ref="0.2"/>
            <geom fromto="-0.05 0 0 0.15 0 0" size="0.06" mass="2.9"/>
            <site name="sole_r" pos="0.05 0 -0.06"/>
          </body>
        </body>
      </body>
      <body name="thigh_l" pos="0 0.05 -0.2">
        <joint name="thigh_l" axis="0 -1 0"/>
        <geom fromto="0 0 0 0 0 -0.45" mass="3.9"/>
        <body name="leg_l" pos="0 0 -0.45">
          <joint name="leg_l" axis="0 -1 0"/>
          <geom fromto="0 0 0 0 0 -0.5" size="0.04" mass="2.7"/>
          <body name="foot_l" pos="0 0 -0.5">
            <joint name="foot_l" axis="0 -1 0" range="-0.8 0.8"/>
            <geom fromto="-0.05 0 0 0.15 0 0" size="0.06" mass="2.9"/>
            <site name="sole_l" pos="0.05 0 -0.06"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
