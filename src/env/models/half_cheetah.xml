<!-- HalfCheetah as gym v2 (half_cheetah.xml) for MuJoCo 2.2.2, written from the tables in docs/environments.md#models.
     Explicit inertials restore the pre-2.1.1 capsule masses and inertias (a capsule counted as a
     cylinder of length L + r), which generated the D4RL data; they already sum to gym's
     settotalmass of 14 kg, so no rescaling is needed. -->
<mujoco model="half_cheetah">
  <compiler angle="radian" coordinate="local" inertiafromgeom="auto"/>
  <option gravity="0 0 -9.81" timestep="0.01" integrator="Euler"/>
  <size nstack="300000" nuser_geom="1"/>
  <default>
    <joint armature=".1" damping=".01" limited="true" stiffness="8" solimplimit="0 .8 .03" solreflimit=".02 1"/>
    <geom conaffinity="0" condim="3" contype="1" friction=".4 .1 .1" rgba="0.8 0.6 .4 1" solimp="0.0 0.8 0.01" solref="0.02 1"/>
    <motor ctrllimited="true" ctrlrange="-1 1"/>
  </default>
  <worldbody>
    <light cutoff="100" diffuse="1 1 1" dir="-0 0 -1.3" directional="true" exponent="1" pos="0 0 1.3" specular=".1 .1 .1"/>
    <geom name="floor" type="plane" conaffinity="1" condim="3" pos="0 0 0" size="40 40 40" rgba=".8 .9 .8 1"/>
    <body name="torso" pos="0 0 .7">
      <inertial pos="0.149138 0 0.024856" mass="6.36031332" fullinertia="0.0248192 0.894454 0.876364 0 -0.0786398 0"/>
      <camera name="track" mode="trackcom" pos="0 -3 0.3" xyaxes="1 0 0 0 0 1"/>
      <joint name="rootx" type="slide" axis="1 0 0" pos="0 0 0" armature="0" damping="0" limited="false" stiffness="0"/>
      <joint name="rootz" type="slide" axis="0 0 1" pos="0 0 0" armature="0" damping="0" limited="false" stiffness="0"/>
      <joint name="rooty" type="hinge" axis="0 1 0" pos="0 0 0" armature="0" damping="0" limited="false" stiffness="0"/>
      <geom name="torso" type="capsule" fromto="-.5 0 0 .5 0 0" size="0.046"/>
      <geom name="head" type="capsule" pos=".6 0 .1" axisangle="0 1 0 .87" size="0.046 .15"/>
      <body name="bthigh" pos="-.5 0 0">
        <inertial pos=".1 0 -.13" mass="1.53524804" fullinertia="0.0101525 0.0152558 0.00672751 0 0.00659708 0"/>
        <joint name="bthigh" type="hinge" axis="0 1 0" pos="0 0 0" range="-.52 1.05" stiffness="240" damping="6"/>
        <geom name="bthigh" type="capsule" pos=".1 0 -.13" axisangle="0 1 0 -3.8" size="0.046 .145"/>
        <body name="bshin" pos=".16 0 -.25">
          <inertial pos="-.14 0 -.07" mass="1.58093995" fullinertia="0.00460685 0.0166083 0.0136741 0 -0.00593421 0"/>
          <joint name="bshin" type="hinge" axis="0 1 0" pos="0 0 0" range="-.785 .785" stiffness="180" damping="4.5"/>
          <geom name="bshin" type="capsule" pos="-.14 0 -.07" axisangle="0 1 0 -2.03" size="0.046 .15" rgba="0.9 0.6 0.6 1"/>
          <body name="bfoot" pos="-.28 0 -.14">
            <inertial pos=".03 0 -.097" mass="1.06919060" fullinertia="0.00513746 0.00544432 0.00143806 0 0.00110876 0"/>
            <joint name="bfoot" type="hinge" axis="0 1 0" pos="0 0 0" range="-.4 .785" stiffness="120" damping="3"/>
            <geom name="bfoot" type="capsule" pos=".03 0 -.097" axisangle="0 1 0 -.27" size="0.046 .094" rgba="0.9 0.6 0.6 1"/>
          </body>
        </body>
      </body>
      <body name="fthigh" pos=".5 0 0">
        <inertial pos="-.07 0 -.12" mass="1.42558747" fullinertia="0.00964957 0.0123185 0.00417721 0 -0.00466139 0"/>
        <joint name="fthigh" type="hinge" axis="0 1 0" pos="0 0 0" range="-1 .7" stiffness="180" damping="4.5"/>
        <geom name="fthigh" type="capsule" pos="-.07 0 -.12" axisangle="0 1 0 .52" size="0.046 .133"/>
        <body name="fshin" pos="-.14 0 -.24">
          <inertial pos=".065 0 -.09" mass="1.17885117" fullinertia="0.00527672 0.0071627 0.0031332 0 0.00275673 0"/>
          <joint name="fshin" type="hinge" axis="0 1 0" pos="0 0 0" range="-1.2 .87" stiffness="120" damping="3"/>
          <geom name="fshin" type="capsule" pos=".065 0 -.09" axisangle="0 1 0 -.6" size="0.046 .106" rgba="0.9 0.6 0.6 1"/>
          <body name="ffoot" pos=".13 0 -.18">
            <inertial pos=".045 0 -.07" mass="0.84986945" fullinertia="0.00226192 0.00289975 0.00153699 0 0.000932315 0"/>
            <joint name="ffoot" type="hinge" axis="0 1 0" pos="0 0 0" range="-.5 .5" stiffness="60" damping="1.5"/>
            <geom name="ffoot" type="capsule" pos=".045 0 -.07" axisangle="0 1 0 -.6" size="0.046 .07" rgba="0.9 0.6 0.6 1"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="bthigh" joint="bthigh" gear="120"/>
    <motor name="bshin" joint="bshin" gear="90"/>
    <motor name="bfoot" joint="bfoot" gear="60"/>
    <motor name="fthigh" joint="fthigh" gear="120"/>
    <motor name="fshin" joint="fshin" gear="60"/>
    <motor name="ffoot" joint="ffoot" gear="30"/>
  </actuator>
</mujoco>
