<!-- A manipulation scene written as MuJoCo users write one: a free ball listed first, a table,
     an object body with two slides and a hinge on the table (a pendulum on a ball joint on it), and a fixed-base arm whose second
     body has two hinges. The arm's tool site is the task frame; the ball, the object and the
     pendulum are not on its chain and are locked where the file draws them (qpos0, the slide's ref). -->
<mujoco model="mjcf_scene">
  <compiler angle="radian" inertiafromgeom="true" autolimits="true"/>
  <default>
    <geom type="capsule" size="0.04" density="500"/>
    <joint armature="0.01"/>
  </default>
  <worldbody>
    <body name="ball" pos="0.6 0.4 0.9">
      <freejoint name="ball_free"/>
      <geom type="sphere" size="0.05" mass="0.3"/>
    </body>
    <geom name="table" type="box" pos="0.6 0 0.4" size="0.4 0.6 0.02"/>
    <body name="object" pos="0.5 -0.2 0.45">
      <joint name="object_x" type="slide" axis="1 0 0" ref="0.1"/>
      <joint name="object_y" type="slide" axis="0 1 0"/>
      <joint name="object_yaw" type="hinge" axis="0 0 1"/>
      <geom type="box" size="0.03 0.03 0.03" mass="0.2"/>
      <body name="pendulum" pos="0 0 0.03">
        <joint name="pendulum_ball" type="ball"/>
        <geom fromto="0 0 0 0 0 0.12" size="0.01" mass="0.05"/>
      </body>
    </body>
    <body name="base" pos="0 0 0.4">
      <geom type="cylinder" size="0.06 0.04"/>
      <body name="link1" pos="0 0 0.05">
        <joint name="j1" axis="0 0 1" range="-3 3"/>
        <geom fromto="0 0 0 0 0 0.2"/>
        <body name="link2" pos="0 0 0.2">
          <joint name="j2" axis="0 1 0" range="-2 2"/>
          <joint name="j3" axis="1 0 0" range="-1.5 1.5" pos="0 0 0.02"/>
          <geom fromto="0 0 0 0.3 0 0"/>
          <body name="link3" pos="0.3 0 0">
            <joint name="j4" axis="0 1 0" range="-2.5 2.5"/>
            <geom fromto="0 0 0 0.25 0 0" size="0.03"/>
            <body name="link4" pos="0.25 0 0">
              <joint name="j5" axis="1 0 0"/>
              <joint name="j6" axis="0 1 0" range="-2 2" ref="0.3"/>
              <geom type="sphere" size="0.04" pos="0.03 0 0"/>
              <site name="tool" pos="0.08 0 0"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
