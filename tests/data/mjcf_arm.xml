<!-- A 7-joint arm written for MuJoCo (not converted from URDF): inertias from geoms with
     density defaults and class inheritance, capsules by fromto, every orientation form,
     degrees, autolimits, an armature default, a hinge with a reference angle, a slide
     joint, a site as the tip. The tests compare the package with MuJoCo's own dynamics. -->
<mujoco model="mjcf_arm">
  <compiler angle="degree" inertiafromgeom="true" autolimits="true"/>
  <default>
    <geom density="300" type="capsule" size="0.04"/>
    <joint armature="0.02" damping="0"/>
    <default class="light">
      <geom density="120"/>
      <default class="tiny">
        <geom type="sphere" size="0.03"/>
        <joint armature="0.005"/>
      </default>
    </default>
  </default>
  <worldbody>
    <body name="base" pos="0 0 0.1">
      <geom type="cylinder" size="0.08 0.05"/>
      <body name="link1" pos="0 0 0.1" euler="0 0 30">
        <joint name="j1" type="hinge" axis="0 0 1" range="-170 170"/>
        <geom fromto="0 0 0 0 0 0.3"/>
        <body name="link2" pos="0 0 0.3" axisangle="1 0 0 90">
          <joint name="j2" axis="0 0 1" range="-100 100" ref="10"/>
          <geom fromto="0 0 0 0.35 0.05 0"/>
          <body name="link3" pos="0.35 0.05 0" xyaxes="0 1 0 -1 0 0">
            <joint name="j3" axis="0 0.6 0.8"/>
            <geom fromto="0 0 0 0 0.3 0" class="light"/>
            <body name="link4" pos="0 0.3 0" zaxis="1 0 0" childclass="light">
              <joint name="j4" type="slide" axis="1 0 0" range="-0.1 0.2"/>
              <geom fromto="0 0 0 0.25 0 0"/>
              <body name="link5" pos="0.25 0 0" quat="0.9 0.1 0.3 0.2">
                <joint name="j5" axis="0 1 0" range="-120 120" pos="0 0 0.02"/>
                <geom fromto="0 0 0 0 0 0.15" size="0.035"/>
                <body name="link6" pos="0 0 0.15" euler="20 -15 40" childclass="tiny">
                  <joint name="j6" axis="1 0 0" range="-90 90"/>
                  <geom pos="0.02 0 0.03"/>
                  <body name="link7" pos="0 0 0.08">
                    <joint name="j7" axis="0 0 1" range="-175 175"/>
                    <geom type="box" size="0.03 0.02 0.01" pos="0 0 0.02" density="800"/>
                    <site name="tool" pos="0.01 0.02 0.09" euler="0 90 0"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
