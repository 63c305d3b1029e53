<!--
  Franka-Panda-like 7-DoF arm with a two-finger parallel gripper, written by the VLS project.

  Kinematics: the published Panda modified-DH table (Craig convention; a, d in metres,
  alpha in radians), flange offset d = 0.107 m, hand rotated -pi/4 about the flange axis,
  TCP 0.1034 m past the flange. Joint ranges are Franka's published position limits.
    joint  a        d      alpha
    1      0        0.333  0
    2      0        0      -pi/2
    3      0        0.316  pi/2
    4      0.0825   0      pi/2
    5      -0.0825  0.384  -pi/2
    6      0        0      pi/2
    7      0.088    0      pi/2
  Body frame i relative to its parent: pos = (a, -sin(alpha) d, cos(alpha) d), euler = (alpha, 0, 0),
  then the joint turns about the body's z axis. panda.urdf describes the same chain.

  Geoms are primitives (capsules, cylinders, boxes) used both for collision and for rendering.
  Arm geoms collide with the world (contype 2) but not with each other (conaffinity 1).
  Links carry gravity compensation, so position actuators track joint targets without droop.
  The gripper: two slide joints coupled by an equality, driven together by one position
  actuator on the tendon "split" (the opening of one finger, 0 closed .. 0.04 m open).
-->
<mujoco model="panda">
  <compiler angle="radian" autolimits="true"/>

  <option integrator="implicitfast" timestep="0.002"/>

  <default>
    <default class="panda">
      <joint armature="0.1" damping="1" frictionloss="0"/>
      <geom contype="2" conaffinity="1" group="0" material="panda_white" condim="3" friction="1 0.005 0.0001"/>
      <position inheritrange="1"/>
      <default class="panda_big">
        <position kp="4500" dampratio="1" forcerange="-87 87"/>
      </default>
      <default class="panda_small">
        <position kp="2000" dampratio="1" forcerange="-12 12"/>
      </default>
      <default class="finger">
        <joint type="slide" range="0 0.04" armature="0.01" damping="2"/>
        <geom type="box" material="panda_dark" condim="4" friction="1.5 0.01 0.0005"
              solref="0.004 1" solimp="0.95 0.99 0.001"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="panda_white" rgba="0.92 0.92 0.92 1" specular="0.2"/>
    <material name="panda_dark" rgba="0.22 0.22 0.24 1" specular="0.1"/>
  </asset>

  <worldbody>
    <body name="link0" childclass="panda">
      <geom name="link0_base" type="cylinder" pos="0 0 0.06" size="0.08 0.06" mass="2.8"/>
      <geom name="link0_column" type="capsule" fromto="-0.03 0 0.08 0 0 0.17" size="0.065" mass="1.0"/>
      <body name="link1" pos="0 0 0.333" gravcomp="1">
        <joint name="joint1" axis="0 0 1" range="-2.8973 2.8973"/>
        <geom name="link1_geom" type="capsule" fromto="0 0 -0.15 0 0 -0.02" size="0.062" mass="4.97"/>
        <geom name="link1_boss" type="capsule" fromto="0 -0.04 0 0 0.04 0" size="0.062" mass="0.5"/>
        <body name="link2" euler="-1.5707963267948966 0 0" gravcomp="1">
          <joint name="joint2" axis="0 0 1" range="-1.7628 1.7628"/>
          <geom name="link2_geom" type="capsule" fromto="0 0 0 0 -0.17 0" size="0.062" mass="0.65"/>
          <body name="link3" pos="0 -0.316 0" euler="1.5707963267948966 0 0" gravcomp="1">
            <joint name="joint3" axis="0 0 1" range="-2.8973 2.8973"/>
            <geom name="link3_geom" type="capsule" fromto="0 0 -0.12 0 0 -0.02" size="0.058" mass="2.8"/>
            <geom name="link3_elbow" type="capsule" fromto="0 0 0 0.0825 0 0" size="0.055" mass="0.43"/>
            <body name="link4" pos="0.0825 0 0" euler="1.5707963267948966 0 0" gravcomp="1">
              <joint name="joint4" axis="0 0 1" range="-3.0718 -0.0698"/>
              <geom name="link4_geom" type="capsule" fromto="0 0 -0.03 0 0 0.03" size="0.055" mass="1.6"/>
              <geom name="link4_arm" type="capsule" fromto="0 0 0 -0.0825 0.1 0" size="0.055" mass="2.0"/>
              <body name="link5" pos="-0.0825 0.384 0" euler="-1.5707963267948966 0 0" gravcomp="1">
                <joint name="joint5" axis="0 0 1" range="-2.8973 2.8973"/>
                <geom name="link5_geom" type="capsule" fromto="0 0 -0.26 0 0 -0.05" size="0.052" mass="1.225"/>
                <body name="link6" euler="1.5707963267948966 0 0" gravcomp="1">
                  <joint name="joint6" axis="0 0 1" range="-0.0175 3.7525"/>
                  <geom name="link6_geom" type="capsule" fromto="0 0 -0.03 0 0 0.01" size="0.05" mass="1.0"/>
                  <geom name="link6_arm" type="capsule" fromto="0 0 0 0.088 0 0" size="0.045" mass="0.666"/>
                  <body name="link7" pos="0.088 0 0" euler="1.5707963267948966 0 0" gravcomp="1">
                    <joint name="joint7" axis="0 0 1" range="-2.8973 2.8973"/>
                    <geom name="link7_geom" type="cylinder" fromto="0 0 -0.02 0 0 0.1" size="0.045" mass="0.735"/>
                    <body name="hand" pos="0 0 0.107" euler="0 0 -0.7853981633974483" gravcomp="1">
                      <geom name="hand_palm" type="box" pos="0 0 0.03" size="0.025 0.1 0.028" mass="0.6"/>
                      <geom name="hand_mount" type="cylinder" pos="0 0 0.002" size="0.04 0.004" mass="0.13"/>
                      <camera name="wrist" pos="0.06 0 0.02" xyaxes="0 -1 0 -0.968 0 -0.25" fovy="75"/>
                      <site name="ee" pos="0 0 0.1034" size="0.006" rgba="1 0.5 0 0.6" group="3"/>
                      <body name="left_finger" pos="0 0 0.0584" gravcomp="1">
                        <joint name="finger_joint1" class="finger" axis="0 1 0"/>
                        <geom name="left_finger_pad" class="finger" pos="0 0.0085 0.024" size="0.01 0.0085 0.021" mass="0.015"/>
                        <geom name="left_finger_root" class="finger" pos="0 0.016 0.0" size="0.01 0.007 0.004" mass="0.005"/>
                      </body>
                      <body name="right_finger" pos="0 0 0.0584" gravcomp="1">
                        <joint name="finger_joint2" class="finger" axis="0 -1 0"/>
                        <geom name="right_finger_pad" class="finger" pos="0 -0.0085 0.024" size="0.01 0.0085 0.021" mass="0.015"/>
                        <geom name="right_finger_root" class="finger" pos="0 -0.016 0.0" size="0.01 0.007 0.004" mass="0.005"/>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <tendon>
    <fixed name="split">
      <joint joint="finger_joint1" coef="0.5"/>
      <joint joint="finger_joint2" coef="0.5"/>
    </fixed>
  </tendon>

  <equality>
    <joint joint1="finger_joint1" joint2="finger_joint2" solref="0.005 1" solimp="0.95 0.99 0.001"/>
  </equality>

  <actuator>
    <position name="actuator1" class="panda_big" joint="joint1"/>
    <position name="actuator2" class="panda_big" joint="joint2"/>
    <position name="actuator3" class="panda_big" joint="joint3"/>
    <position name="actuator4" class="panda_big" joint="joint4"/>
    <position name="actuator5" class="panda_small" joint="joint5"/>
    <position name="actuator6" class="panda_small" joint="joint6"/>
    <position name="actuator7" class="panda_small" joint="joint7"/>
    <position name="gripper" class="panda" tendon="split" kp="800" dampratio="1" inheritrange="0" ctrlrange="0 0.04" forcerange="-60 60"/>
  </actuator>
</mujoco>
