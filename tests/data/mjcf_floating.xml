<!-- A floating base under a <freejoint> carrying a 4-joint arm, in zero gravity, written
     for MuJoCo: geom masses, an explicit <inertial> with fullinertia, an unlimited hinge,
     a site as the tip; an actuator and joint damping that these dynamics ignore (said once). -->
<mujoco model="mjcf_floating">
  <compiler angle="radian" inertiafromgeom="auto"/>
  <option gravity="0 0 0"/>
  <worldbody>
    <body name="torso" pos="0.1 -0.2 0.8" quat="0.8 0.2 0.4 0.4">
      <freejoint name="root"/>
      <geom type="box" size="0.2 0.15 0.1" mass="12"/>
      <body name="shoulder" pos="0.2 0 0.1">
        <joint name="s1" axis="0 1 0" damping="0.5"/>
        <inertial pos="0.02 0 0.05" mass="1.5" fullinertia="0.01 0.012 0.008 0.001 -0.0005 0.0002"/>
        <body name="upper" pos="0 0 0.1" euler="0.3 0 0">
          <joint name="s2" axis="1 0 0" range="-1.5 1.5"/>
          <geom type="capsule" fromto="0 0 0 0 0 0.3" size="0.04" mass="1.2"/>
          <body name="fore" pos="0 0 0.3">
            <joint name="e1" axis="0 1 0" range="-2 2" armature="0.01"/>
            <geom type="capsule" fromto="0 0 0 0.25 0 0" size="0.035" mass="0.8"/>
            <body name="hand" pos="0.25 0 0" axisangle="0 0 1 0.7">
              <joint name="w1" axis="1 0 0" range="-2 2"/>
              <geom type="sphere" size="0.05" pos="0.03 0 0" mass="0.4"/>
              <site name="palm" pos="0.08 0.01 0"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="m_s1" joint="s1" gear="50"/>
  </actuator>
</mujoco>
