<!-- A floating humanoid written as MuJoCo's humanoid models are: a <freejoint> torso, two
     hinges in the waist body (abdomen_z, abdomen_y) and in each shoulder body, three in each
     hip body (x, z, y), knees with a reference angle, two hinges in each ankle and wrist body,
     capsules by fromto, degrees, a joint default with armature, an explicit <inertial>.
     Hands and feet are the task frames (sites). -->
<mujoco model="mjcf_humanoid">
  <compiler angle="degree" inertiafromgeom="true"/>
  <default>
    <joint armature="0.02" range="-60 60"/>
    <geom type="capsule" size="0.05" density="1000"/>
    <default class="small">
      <joint armature="0.005" range="-45 45"/>
      <geom size="0.03"/>
    </default>
  </default>
  <worldbody>
    <body name="torso" pos="0 0 1.4">
      <freejoint name="root"/>
      <geom fromto="0 -0.07 0 0 0.07 0" size="0.07"/>
      <geom name="head" type="sphere" pos="0 0 0.19" size="0.09"/>
      <body name="upper_arm_r" pos="0 -0.17 0.06">
        <joint name="shoulder1_r" axis="2 1 1" range="-85 60"/>
        <joint name="shoulder2_r" axis="0 -1 1" range="-85 60"/>
        <geom fromto="0 0 0 0.16 -0.16 -0.16" size="0.04"/>
        <body name="lower_arm_r" pos="0.18 -0.18 -0.18">
          <joint name="elbow_r" axis="0 -1 1" range="-90 50"/>
          <geom fromto="0.01 0.01 0.01 0.17 0.17 0.17" size="0.031"/>
          <body name="hand_r" pos="0.18 0.18 0.18" childclass="small">
            <joint name="wrist1_r" axis="1 0 0"/>
            <joint name="wrist2_r" axis="0 1 0" pos="0.02 0 0"/>
            <geom type="sphere" size="0.04" pos="0.03 0 0"/>
            <site name="palm_r" pos="0.05 0 0"/>
          </body>
        </body>
      </body>
      <body name="upper_arm_l" pos="0 0.17 0.06">
        <joint name="shoulder1_l" axis="2 -1 1" range="-60 85"/>
        <joint name="shoulder2_l" axis="0 1 1" range="-60 85"/>
        <geom fromto="0 0 0 0.16 0.16 -0.16" size="0.04"/>
        <body name="lower_arm_l" pos="0.18 0.18 -0.18">
          <joint name="elbow_l" axis="0 -1 -1" range="-90 50"/>
          <geom fromto="0.01 -0.01 0.01 0.17 -0.17 0.17" size="0.031"/>
          <body name="hand_l" pos="0.18 -0.18 0.18" childclass="small">
            <joint name="wrist1_l" axis="1 0 0"/>
            <joint name="wrist2_l" axis="0 1 0" pos="0.02 0 0"/>
            <geom type="sphere" size="0.04" pos="0.03 0 0"/>
            <site name="palm_l" pos="0.05 0 0"/>
          </body>
        </body>
      </body>
      <body name="pelvis" pos="0 0 -0.26" quat="1 0 -0.002 0">
        <joint name="abdomen_z" axis="0 0 1" range="-45 45" pos="0 0 0.065"/>
        <joint name="abdomen_y" axis="0 1 0" range="-75 30" pos="0 0 0.065"/>
        <inertial pos="0 0 0.02" mass="8.5" diaginertia="0.08 0.06 0.09"/>
        <geom fromto="-0.02 -0.07 0 -0.02 0.07 0" size="0.09"/>
        <body name="thigh_r" pos="0 -0.1 -0.04">
          <joint name="hip_x_r" axis="1 0 0" range="-25 5"/>
          <joint name="hip_z_r" axis="0 0 1" range="-60 35"/>
          <joint name="hip_y_r" axis="0 1 0" range="-110 20"/>
          <geom fromto="0 0 0 0 0.01 -0.34" size="0.06"/>
          <body name="shin_r" pos="0 0.01 -0.403">
            <joint name="knee_r" pos="0 0 0.02" axis="0 -1 0" range="-160 -2" ref="-5"/>
            <geom fromto="0 0 0 0 0 -0.3" size="0.049"/>
            <body name="foot_r" pos="0 0 -0.39" childclass="small">
              <joint name="ankle_y_r" axis="0 1 0" pos="0 0 0.08"/>
              <joint name="ankle_x_r" axis="1 0 0.5" pos="0 0 0.04"/>
              <geom fromto="-0.07 -0.02 0 0.14 -0.04 0" size="0.027"/>
              <site name="sole_r" pos="0.03 -0.03 -0.03"/>
            </body>
          </body>
        </body>
        <body name="thigh_l" pos="0 0.1 -0.04">
          <joint name="hip_x_l" axis="-1 0 0" range="-25 5"/>
          <joint name="hip_z_l" axis="0 0 -1" range="-60 35"/>
          <joint name="hip_y_l" axis="0 1 0" range="-110 20"/>
          <geom fromto="0 0 0 0 -0.01 -0.34" size="0.06"/>
          <body name="shin_l" pos="0 -0.01 -0.403">
            <joint name="knee_l" pos="0 0 0.02" axis="0 -1 0" range="-160 -2"/>
            <geom fromto="0 0 0 0 0 -0.3" size="0.049"/>
            <body name="foot_l" pos="0 0 -0.39" childclass="small">
              <joint name="ankle_y_l" axis="0 1 0" pos="0 0 0.08"/>
              <joint name="ankle_x_l" axis="-1 0 0.5" pos="0 0 0.04"/>
              <geom fromto="-0.07 0.02 0 0.14 0.04 0" size="0.027"/>
              <site name="sole_l" pos="0.03 0.03 -0.03"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
