<!-- An arm with a ball joint in its chain, written for MuJoCo: a shoulder hinge, a ball joint
     off its body's origin (pos) with an armature and a cone range, an elbow hinge, a wrist
     with two hinges in one body, inertias from geoms, the tool site as the task frame. -->
<mujoco model="mjcf_ball_arm">
  <compiler angle="degree" inertiafromgeom="true" autolimits="true"/>
  <default>
    <geom type="capsule" size="0.04" density="600"/>
    <joint armature="0.02"/>
  </default>
  <worldbody>
    <body name="base" pos="0 0 0.2">
      <geom type="cylinder" size="0.07 0.05"/>
      <body name="turret" pos="0 0 0.06">
        <joint name="yaw" axis="0 0 1" range="-170 170"/>
        <geom fromto="0 0 0 0 0 0.15"/>
        <body name="upper" pos="0 0 0.2" euler="0 20 0">
          <joint name="shoulder" type="ball" pos="0 0 -0.05" range="0 120" armature="0.05"/>
          <geom fromto="0 0 0 0.3 0 0.05"/>
          <body name="fore" pos="0.3 0 0.05">
            <joint name="elbow" axis="0 1 0" range="-150 10"/>
            <geom fromto="0 0 0 0.25 0 0" size="0.03"/>
            <body name="hand" pos="0.25 0 0">
              <joint name="wrist_pitch" axis="0 1 0" range="-90 90"/>
              <joint name="wrist_roll" axis="1 0 0" range="-170 170" pos="0.02 0 0"/>
              <geom type="box" size="0.03 0.04 0.02" pos="0.04 0 0"/>
              <site name="tool" pos="0.08 0 0"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
