<mujoco model="baxter">
  <!--
    Rethink Robotics Baxter: torso on pedestal, pan head, two 7-DoF arms with electric parallel
    grippers (extended narrow fingers). Kinematics, limits and inertials from the official
    baxter_common description (baxter_base.urdf.xacro, rethink_electric_gripper.xacro); geometry is
    primitive (cylinders/boxes sized from the URDF collision cylinders and the STL bounding boxes).
    Sources, approximations and the verified zero-pose FK table: see README.md next to this file.

    Frames: world z up; the body "base" (Baxter base frame: x forward, y left) is 0.93 m above the
    floor. The floor is not part of this file (see scene_baxter.xml).
  -->
  <compiler angle="radian" autolimits="true"/>

  <option timestep="0.002" integrator="implicitfast"/>

  <default>
    <default class="baxter">
      <joint axis="0 0 1" damping="0.7" armature="0.01"/>
      <site group="4"/>
      <default class="visual">
        <geom type="cylinder" contype="0" conaffinity="0" group="2"/>
      </default>
      <default class="collision">
        <geom type="cylinder" group="3"/>
        <default class="pad">
          <geom type="box" friction="1.5 0.005 0.0001" priority="1"/>
        </default>
      </default>
      <!-- kv is set per actuator: critically damped at the home pose (see README.md). -->
      <default class="shoulder_elbow">
        <position kp="2000" forcerange="-50 50"/>
      </default>
      <default class="wrist">
        <position kp="300" forcerange="-15 15"/>
      </default>
      <default class="head">
        <position kp="20" dampratio="1" forcerange="-5 5"/>
      </default>
      <default class="finger">
        <joint type="slide" axis="0 1 0" armature="0.005"/>
        <position kp="1000" dampratio="1" forcerange="-20 20"/>
      </default>
      <default class="ft">
        <site type="sphere" size="0.01" rgba="0 0.8 0 1"/>
      </default>
      <default class="endpoint">
        <site type="sphere" size="0.008" rgba="1 0.6 0 1"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="red" rgba="0.62 0.07 0.07 1"/>
    <material name="dark" rgba="0.15 0.15 0.16 1"/>
    <material name="grey" rgba="0.55 0.56 0.58 1"/>
    <material name="screen" rgba="0.1 0.3 0.5 1"/>
  </asset>

  <worldbody>
    <body name="base" pos="0 0 0.93" childclass="baxter">
      <body name="torso">
        <inertial pos="0 0 0" mass="35.336455" fullinertia="1.849155 1.662671 0.802239 -0.000354 -0.154188 0.003292"/>
        <geom class="visual" type="box" size="0.2095 0.17 0.341" pos="-0.0095 0 0.279" material="dark"/>
        <geom class="collision" type="box" size="0.2095 0.17 0.341" pos="-0.0095 0 0.279"/>
        <geom class="visual" size="0.05 0.1275" pos="0.06 0 0.7475" material="grey"/>
        <geom class="collision" size="0.05 0.1275" pos="0.06 0 0.7475"/>
        <geom class="visual" size="0.085 0.005" pos="0.06 0 0.82653" material="grey"/>
        <body name="head" pos="0.06 0 0.686">
          <inertial pos="0 0 0" mass="0.547767" fullinertia="0.004641 0.003295 0.003415 0.000159 0.000242 -0.001324"/>
          <joint name="head_pan" class="head" range="-1.3963 1.3963"/>
          <geom class="visual" size="0.075 0.052" pos="0 0 -0.01347" material="dark"/>
          <geom class="collision" size="0.075 0.052" pos="0 0 -0.01347"/>
          <body name="screen" pos="0.1227 0 0" quat="0.4530977 0.5428634 0.5428654 0.4530994">
            <inertial pos="0 0 0" mass="0.440171" fullinertia="0.004006 0.0028 0.001509 0.00023 0.000002 0.000029"/>
            <geom class="visual" type="box" size="0.0395 0.094 0.134" pos="0.0155 -0.005 0" material="dark"/>
            <geom class="collision" type="box" size="0.0395 0.094 0.134" pos="0.0155 -0.005 0"/>
            <geom class="visual" type="box" size="0.001 0.085 0.125" pos="-0.0245 -0.005 0" material="screen"/>
          </body>
        </body>
        <!-- left arm (identical copy of the other arm, not a mirror image). Links
             upper_shoulder..wrist use gravcomp=1, standing in for Baxter's gravity-compensating
             controller; hand and gripper are not compensated. -->
        <body name="left_arm_mount" pos="0.024645 0.219645 0.118588" quat="0.9238792 0 0 0.3826843">
          <body name="left_upper_shoulder" pos="0.055695 0 0.011038" gravcomp="1">
            <inertial pos="0.01783 0.00086 0.19127" mass="5.70044" fullinertia="0.04709102262 0.03766976455 0.03595988478 0.00012787556 0.00614870039 0.00078086899"/>
            <joint name="left_s0" class="shoulder_elbow" range="-1.70167993878 1.70167993878"/>
            <geom class="visual" size="0.06 0.1361" pos="0 0 0.1361" material="red"/>
            <geom class="collision" size="0.06 0.1361" pos="0 0 0.1361"/>
            <body name="left_lower_shoulder" pos="0.069 0 0.27035" quat="0.7071068 -0.7071068 0 0" gravcomp="1">
              <inertial pos="0.06845 0.00269 -0.00529" mass="3.22698" fullinertia="0.01175209419 0.0278859752 0.02078749298 -0.00030096398 0.00207675762 -0.00018821993"/>
              <joint name="left_s1" class="shoulder_elbow" range="-2.147 1.047"/>
              <geom class="visual" size="0.06 0.06" material="dark"/>
              <geom class="collision" size="0.06 0.06"/>
              <body name="left_upper_elbow" pos="0.102 0 0" quat="0.5 0.5 0.5 0.5" gravcomp="1">
                <inertial pos="-0.00276 0.00132 0.18086" mass="4.31272" fullinertia="0.02661733557 0.02844355207 0.01248008322 0.00029270634 0.00392189887 0.0010838933"/>
                <joint name="left_e0" class="shoulder_elbow" range="-3.05417993878 3.05417993878"/>
                <geom class="visual" size="0.06 0.0535" pos="0 0 -0.0535" material="dark"/>
                <geom class="collision" size="0.06 0.0535" pos="0 0 -0.0535"/>
                <geom class="visual" size="0.06 0.1365" pos="0 0 0.1415" material="red"/>
                <geom class="collision" size="0.06 0.1365" pos="0 0 0.1415"/>
                <body name="left_lower_elbow" pos="0.069 0 0.26242" quat="0.5 -0.5 -0.5 -0.5" gravcomp="1">
                  <inertial pos="0.02611 0.00159 -0.01117" mass="2.07206" fullinertia="0.00711582686 0.01318227876 0.00926852064 0.00036036173 0.0007459496 -0.00019663418"/>
                  <joint name="left_e1" class="shoulder_elbow" range="-0.05 2.618"/>
                  <geom class="visual" size="0.06 0.05" material="dark"/>
                  <geom class="collision" size="0.06 0.05"/>
                  <body name="left_upper_forearm" pos="0.10359 0 0" quat="0.5 0.5 0.5 0.5" gravcomp="1">
                    <inertial pos="-0.00168 0.0046 0.13952" mass="2.24665" fullinertia="0.01667742825 0.01675457264 0.0037463115 0.00018403705 0.00018657629 -0.00064732352"/>
                    <joint name="left_w0" class="wrist" range="-3.059 3.059"/>
                    <geom class="visual" size="0.06 0.044" pos="0 0 -0.044" material="dark"/>
                    <geom class="collision" size="0.06 0.044" pos="0 0 -0.044"/>
                    <geom class="visual" size="0.06 0.136" pos="0 0 0.1204" material="red"/>
                    <geom class="collision" size="0.06 0.136" pos="0 0 0.1204"/>
                    <body name="left_lower_forearm" pos="0.01 0 0.2707" quat="0.5 -0.5 -0.5 -0.5" gravcomp="1">
                      <inertial pos="0.06041 0.00697 0.006" mass="1.60979" fullinertia="0.00387607152 0.00700537914 0.0055275524 -0.00044384784 -0.00021115038 0.00015348067"/>
                      <joint name="left_w1" class="wrist" range="-1.57079632679 2.094"/>
                      <geom class="visual" size="0.06 0.05" material="dark"/>
                      <geom class="collision" size="0.06 0.05"/>
                      <body name="left_wrist" pos="0.115975 0 0" quat="0.5 0.5 0.5 0.5" gravcomp="1">
                        <inertial pos="0.00198 0.00125 0.01855" mass="0.35093" fullinertia="0.00025289155 0.0002688601 0.0003074118 0.00000575311 -0.00000159345 -0.00000519818"/>
                        <joint name="left_w2" class="wrist" range="-3.059 3.059"/>
                        <geom class="visual" size="0.06 0.0825" material="red"/>
                        <geom class="collision" size="0.06 0.0825"/>
                        <!-- No gravcomp from here down: the wrist F/T site must carry this weight. -->
                        <body name="left_hand" pos="0 0 0.11355">
                          <inertial pos="0.01093 0.00042 -0.01532" mass="0.19125" fullinertia="0.00017588 0.00021166377 0.00023745397 0.00000147073 0.0000243633 0.00000172689"/>
                          <geom class="visual" size="0.04 0.0232" pos="0 0 -0.0232" material="dark"/>
                          <geom class="collision" size="0.04 0.0232" pos="0 0 -0.0232"/>
                          <site name="left_ft" class="ft"/>
                          <body name="left_gripper_base" pos="0 0 0.025">
                            <inertial pos="0 0 0" mass="0.3" diaginertia="0.000313 0.000126 0.000313"/>
                            <geom class="visual" size="0.029 0.05" quat="1 1 0 0" material="dark"/>
                            <geom class="collision" size="0.029 0.05" quat="1 1 0 0"/>
                            <body name="left_gripper_l_finger" pos="0 -0.0015 0.02">
                              <inertial pos="0 0.0145 0.07" mass="0.03" diaginertia="3.3e-05 3.3e-05 1.5e-06"/>
                              <joint name="left_gripper_l_finger_joint" class="finger" range="0 0.020833"/>
                              <geom class="visual" type="box" size="0.005 0.00675 0.05635" pos="0 0.01725 0.0615" material="dark"/>
                              <geom class="collision" type="box" size="0.005 0.00675 0.05635" pos="0 0.01725 0.0615"/>
                              <geom class="visual" type="box" size="0.021 0.00325 0.0185" pos="0 0.00725 0.0942" material="grey"/>
                              <geom class="pad" size="0.021 0.00325 0.0185" pos="0 0.00725 0.0942"/>
                            </body>
                            <body name="left_gripper_r_finger" pos="0 0.0015 0.02">
                              <inertial pos="0 -0.0145 0.07" mass="0.03" diaginertia="3.3e-05 3.3e-05 1.5e-06"/>
                              <joint name="left_gripper_r_finger_joint" class="finger" range="-0.020833 0"/>
                              <geom class="visual" type="box" size="0.005 0.00675 0.05635" pos="0 -0.01725 0.0615" material="dark"/>
                              <geom class="collision" type="box" size="0.005 0.00675 0.05635" pos="0 -0.01725 0.0615"/>
                              <geom class="visual" type="box" size="0.021 0.00325 0.0185" pos="0 -0.00725 0.0942" material="grey"/>
                              <geom class="pad" size="0.021 0.00325 0.0185" pos="0 -0.00725 0.0942"/>
                            </body>
                            <!-- SDK endpoint frame (URDF joint left_endpoint): finger length + 0.02 -->
                            <body name="left_gripper" pos="0 0 0.1327">
                              <site name="left_endpoint" class="endpoint"/>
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
        </body>
        <!-- right arm (identical copy of the other arm, not a mirror image). Links
             upper_shoulder..wrist use gravcomp=1, standing in for Baxter's gravity-compensating
             controller; hand and gripper are not compensated. -->
        <body name="right_arm_mount" pos="0.024645 -0.219645 0.118588" quat="0.9238792 0 0 -0.3826843">
          <body name="right_upper_shoulder" pos="0.055695 0 0.011038" gravcomp="1">
            <inertial pos="0.01783 0.00086 0.19127" mass="5.70044" fullinertia="0.04709102262 0.03766976455 0.03595988478 0.00012787556 0.00614870039 0.00078086899"/>
            <joint name="right_s0" class="shoulder_elbow" range="-1.70167993878 1.70167993878"/>
            <geom class="visual" size="0.06 0.1361" pos="0 0 0.1361" material="red"/>
            <geom class="collision" size="0.06 0.1361" pos="0 0 0.1361"/>
            <body name="right_lower_shoulder" pos="0.069 0 0.27035" quat="0.7071068 -0.7071068 0 0" gravcomp="1">
              <inertial pos="0.06845 0.00269 -0.00529" mass="3.22698" fullinertia="0.01175209419 0.0278859752 0.02078749298 -0.00030096398 0.00207675762 -0.00018821993"/>
              <joint name="right_s1" class="shoulder_elbow" range="-2.147 1.047"/>
              <geom class="visual" size="0.06 0.06" material="dark"/>
              <geom class="collision" size="0.06 0.06"/>
              <body name="right_upper_elbow" pos="0.102 0 0" quat="0.5 0.5 0.5 0.5" gravcomp="1">
                <inertial pos="-0.00276 0.00132 0.18086" mass="4.31272" fullinertia="0.02661733557 0.02844355207 0.01248008322 0.00029270634 0.00392189887 0.0010838933"/>
                <joint name="right_e0" class="shoulder_elbow" range="-3.05417993878 3.05417993878"/>
                <geom class="visual" size="0.06 0.0535" pos="0 0 -0.0535" material="dark"/>
                <geom class="collision" size="0.06 0.0535" pos="0 0 -0.0535"/>
                <geom class="visual" size="0.06 0.1365" pos="0 0 0.1415" material="red"/>
                <geom class="collision" size="0.06 0.1365" pos="0 0 0.1415"/>
                <body name="right_lower_elbow" pos="0.069 0 0.26242" quat="0.5 -0.5 -0.5 -0.5" gravcomp="1">
                  <inertial pos="0.02611 0.00159 -0.01117" mass="2.07206" fullinertia="0.00711582686 0.01318227876 0.00926852064 0.00036036173 0.0007459496 -0.00019663418"/>
                  <joint name="right_e1" class="shoulder_elbow" range="-0.05 2.618"/>
                  <geom class="visual" size="0.06 0.05" material="dark"/>
                  <geom class="collision" size="0.06 0.05"/>
                  <body name="right_upper_forearm" pos="0.10359 0 0" quat="0.5 0.5 0.5 0.5" gravcomp="1">
                    <inertial pos="-0.00168 0.0046 0.13952" mass="2.24665" fullinertia="0.01667742825 0.01675457264 0.0037463115 0.00018403705 0.00018657629 -0.00064732352"/>
                    <joint name="right_w0" class="wrist" range="-3.059 3.059"/>
                    <geom class="visual" size="0.06 0.044" pos="0 0 -0.044" material="dark"/>
                    <geom class="collision" size="0.06 0.044" pos="0 0 -0.044"/>
                    <geom class="visual" size="0.06 0.136" pos="0 0 0.1204" material="red"/>
                    <geom class="collision" size="0.06 0.136" pos="0 0 0.1204"/>
                    <body name="right_lower_forearm" pos="0.01 0 0.2707" quat="0.5 -0.5 -0.5 -0.5" gravcomp="1">
                      <inertial pos="0.06041 0.00697 0.006" mass="1.60979" fullinertia="0.00387607152 0.00700537914 0.0055275524 -0.00044384784 -0.00021115038 0.00015348067"/>
                      <joint name="right_w1" class="wrist" range="-1.57079632679 2.094"/>
                      <geom class="visual" size="0.06 0.05" material="dark"/>
                      <geom class="collision" size="0.06 0.05"/>
                      <body name="right_wrist" pos="0.115975 0 0" quat="0.5 0.5 0.5 0.5" gravcomp="1">
                        <inertial pos="0.00198 0.00125 0.01855" mass="0.35093" fullinertia="0.00025289155 0.0002688601 0.0003074118 0.00000575311 -0.00000159345 -0.00000519818"/>
                        <joint name="right_w2" class="wrist" range="-3.059 3.059"/>
                        <geom class="visual" size="0.06 0.0825" material="red"/>
                        <geom class="collision" size="0.06 0.0825"/>
                        <!-- No gravcomp from here down: the wrist F/T site must carry this weight. -->
                        <body name="right_hand" pos="0 0 0.11355">
                          <inertial pos="0.01093 0.00042 -0.01532" mass="0.19125" fullinertia="0.00017588 0.00021166377 0.00023745397 0.00000147073 0.0000243633 0.00000172689"/>
                          <geom class="visual" size="0.04 0.0232" pos="0 0 -0.0232" material="dark"/>
                          <geom class="collision" size="0.04 0.0232" pos="0 0 -0.0232"/>
                          <site name="right_ft" class="ft"/>
                          <body name="right_gripper_base" pos="0 0 0.025">
                            <inertial pos="0 0 0" mass="0.3" diaginertia="0.000313 0.000126 0.000313"/>
                            <geom class="visual" size="0.029 0.05" quat="1 1 0 0" material="dark"/>
                            <geom class="collision" size="0.029 0.05" quat="1 1 0 0"/>
                            <body name="right_gripper_l_finger" pos="0 -0.0015 0.02">
                              <inertial pos="0 0.0145 0.07" mass="0.03" diaginertia="3.3e-05 3.3e-05 1.5e-06"/>
                              <joint name="right_gripper_l_finger_joint" class="finger" range="0 0.020833"/>
                              <geom class="visual" type="box" size="0.005 0.00675 0.05635" pos="0 0.01725 0.0615" material="dark"/>
                              <geom class="collision" type="box" size="0.005 0.00675 0.05635" pos="0 0.01725 0.0615"/>
                              <geom class="visual" type="box" size="0.021 0.00325 0.0185" pos="0 0.00725 0.0942" material="grey"/>
                              <geom class="pad" size="0.021 0.00325 0.0185" pos="0 0.00725 0.0942"/>
                            </body>
                            <body name="right_gripper_r_finger" pos="0 0.0015 0.02">
                              <inertial pos="0 -0.0145 0.07" mass="0.03" diaginertia="3.3e-05 3.3e-05 1.5e-06"/>
                              <joint name="right_gripper_r_finger_joint" class="finger" range="-0.020833 0"/>
                              <geom class="visual" type="box" size="0.005 0.00675 0.05635" pos="0 -0.01725 0.0615" material="dark"/>
                              <geom class="collision" type="box" size="0.005 0.00675 0.05635" pos="0 -0.01725 0.0615"/>
                              <geom class="visual" type="box" size="0.021 0.00325 0.0185" pos="0 -0.00725 0.0942" material="grey"/>
                              <geom class="pad" size="0.021 0.00325 0.0185" pos="0 -0.00725 0.0942"/>
                            </body>
                            <!-- SDK endpoint frame (URDF joint right_endpoint): finger length + 0.02 -->
                            <body name="right_gripper" pos="0 0 0.1327">
                              <site name="right_endpoint" class="endpoint"/>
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
        </body>
        <!-- Pedestal: column + feet plate; the plate bottom is the floor (z = 0 in world). -->
        <body name="pedestal">
          <inertial pos="0 0 0" mass="60.86397744" fullinertia="5.0635929 6.08689388 4.96191932 0.00103417 0.80199628 0.00105311"/>
          <geom class="visual" size="0.15 0.379" pos="-0.04 0 -0.441" material="grey"/>
          <geom class="collision" size="0.15 0.379" pos="-0.04 0 -0.441"/>
          <geom class="visual" type="box" size="0.4595 0.416 0.05" pos="-0.0425 0 -0.88" material="dark"/>
          <geom class="collision" type="box" size="0.4595 0.416 0.05" pos="-0.0425 0 -0.88"/>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <exclude body1="torso" body2="head"/>
    <exclude body1="torso" body2="screen"/>
    <exclude body1="torso" body2="left_upper_shoulder"/>
    <exclude body1="torso" body2="left_lower_shoulder"/>
    <exclude body1="left_upper_shoulder" body2="left_upper_elbow"/>
    <exclude body1="left_lower_shoulder" body2="left_lower_elbow"/>
    <exclude body1="left_upper_elbow" body2="left_upper_forearm"/>
    <exclude body1="left_lower_elbow" body2="left_lower_forearm"/>
    <exclude body1="left_upper_forearm" body2="left_wrist"/>
    <exclude body1="left_lower_forearm" body2="left_hand"/>
    <exclude body1="left_wrist" body2="left_gripper_base"/>
    <exclude body1="left_hand" body2="left_gripper_l_finger"/>
    <exclude body1="left_hand" body2="left_gripper_r_finger"/>
    <exclude body1="left_gripper_l_finger" body2="left_gripper_r_finger"/>
    <exclude body1="torso" body2="right_upper_shoulder"/>
    <exclude body1="torso" body2="right_lower_shoulder"/>
    <exclude body1="right_upper_shoulder" body2="right_upper_elbow"/>
    <exclude body1="right_lower_shoulder" body2="right_lower_elbow"/>
    <exclude body1="right_upper_elbow" body2="right_upper_forearm"/>
    <exclude body1="right_lower_elbow" body2="right_lower_forearm"/>
    <exclude body1="right_upper_forearm" body2="right_wrist"/>
    <exclude body1="right_lower_forearm" body2="right_hand"/>
    <exclude body1="right_wrist" body2="right_gripper_base"/>
    <exclude body1="right_hand" body2="right_gripper_l_finger"/>
    <exclude body1="right_hand" body2="right_gripper_r_finger"/>
    <exclude body1="right_gripper_l_finger" body2="right_gripper_r_finger"/>
  </contact>

  <equality>
    <!-- URDF mimic: r_finger = -l_finger; one actuator drives both fingers. -->
    <joint name="left_gripper_coupling" joint1="left_gripper_r_finger_joint" joint2="left_gripper_l_finger_joint" polycoef="0 -1 0 0 0" solref="0.005 1"/>
    <joint name="right_gripper_coupling" joint1="right_gripper_r_finger_joint" joint2="right_gripper_l_finger_joint" polycoef="0 -1 0 0 0" solref="0.005 1"/>
  </equality>

  <actuator>
    <position name="head_pan" class="head" joint="head_pan" ctrlrange="-1.3963 1.3963"/>
    <position name="left_s0" class="shoulder_elbow" joint="left_s0" kv="170" ctrlrange="-1.70167993878 1.70167993878"/>
    <position name="left_s1" class="shoulder_elbow" joint="left_s1" kv="150" ctrlrange="-2.147 1.047"/>
    <position name="left_e0" class="shoulder_elbow" joint="left_e0" kv="75" ctrlrange="-3.05417993878 3.05417993878"/>
    <position name="left_e1" class="shoulder_elbow" joint="left_e1" kv="70" ctrlrange="-0.05 2.618"/>
    <position name="left_w0" class="wrist" joint="left_w0" kv="9" ctrlrange="-3.059 3.059"/>
    <position name="left_w1" class="wrist" joint="left_w1" kv="9" ctrlrange="-1.57079632679 2.094"/>
    <position name="left_w2" class="wrist" joint="left_w2" kv="4" ctrlrange="-3.059 3.059"/>
    <position name="left_gripper" class="finger" joint="left_gripper_l_finger_joint" ctrlrange="0 0.020833"/>
    <position name="right_s0" class="shoulder_elbow" joint="right_s0" kv="170" ctrlrange="-1.70167993878 1.70167993878"/>
    <position name="right_s1" class="shoulder_elbow" joint="right_s1" kv="150" ctrlrange="-2.147 1.047"/>
    <position name="right_e0" class="shoulder_elbow" joint="right_e0" kv="75" ctrlrange="-3.05417993878 3.05417993878"/>
    <position name="right_e1" class="shoulder_elbow" joint="right_e1" kv="70" ctrlrange="-0.05 2.618"/>
    <position name="right_w0" class="wrist" joint="right_w0" kv="9" ctrlrange="-3.059 3.059"/>
    <position name="right_w1" class="wrist" joint="right_w1" kv="9" ctrlrange="-1.57079632679 2.094"/>
    <position name="right_w2" class="wrist" joint="right_w2" kv="4" ctrlrange="-3.059 3.059"/>
    <position name="right_gripper" class="finger" joint="right_gripper_l_finger_joint" ctrlrange="0 0.020833"/>
  </actuator>

  <sensor>
    <force name="left_wrist_force" site="left_ft"/>
    <torque name="left_wrist_torque" site="left_ft"/>
    <force name="right_wrist_force" site="right_ft"/>
    <torque name="right_wrist_torque" site="right_ft"/>
  </sensor>

  <keyframe>
    <key name="home"
      qpos="0
        0 -0.55 0 0.75 0 1.26 0 0.020833 -0.020833
        0 -0.55 0 0.75 0 1.26 0 0.020833 -0.020833"
      ctrl="0
        0 -0.55 0 0.75 0 1.26 0 0.020833
        0 -0.55 0 0.75 0 1.26 0 0.020833"/>
  </keyframe>
</mujoco>
