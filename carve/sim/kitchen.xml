<!--
  carve's kitchen: a mobile manipulator in the spirit of IIT's R1 and a small kitchen.
  Written for carve (carve/sim/); loaded by carve run with robot mujoco.

  Units: lengths [m], masses [kg], angles [rad], time [s], forces [N], torques [N m].
  Frames: the world's is the map frame of trees/fetch_bottle.ini: x ahead of "home",
  y to the left, z up, the floor at z = 0. The robot's base frame has x forward.

  The places of trees/fetch_bottle.ini are sites here (place_home, place_kitchen,
  place_table: their x, y and heading); carve/sim/scene.py checks that the two agree.
  Where the bottle starts is read from the .ini too (its free joint is placed there).

  Collision groups (contype / conaffinity bits): 1 = the environment (floor, counter,
  table, obstacle), 2 = the robot, 4 = objects (the bottle). The environment collides
  with the robot and objects, the robot with the environment and objects, never with
  itself; objects with both.
  Geom groups (rendering, perception): 0 environment, 1 robot, 2 objects.
-->
<mujoco model="carve_kitchen">
  <compiler angle="radian" autolimits="true"/>

  <!-- 2 ms steps; elliptic friction cones with impratio 10 and noslip iterations keep a
       held bottle from creeping out of a friction grasp. -->
  <option timestep="0.002" integrator="implicitfast" cone="elliptic" impratio="10"
          noslip_iterations="3"/>

  <visual>
    <global offwidth="640" offheight="480"/>
    <quality shadowsize="0"/>
  </visual>

  <default>
    <geom contype="1" conaffinity="6" group="0" friction="1 0.01 0.001"/>
    <default class="robot">
      <geom contype="2" conaffinity="5" group="1" rgba="0.75 0.77 0.8 1"/>
      <joint damping="2" armature="0.05"/>
      <!-- arm joints are position servos: kp [N m/rad], critically damped -->
      <position kp="300" dampratio="1" forcerange="-60 60"/>
      <default class="finger">
        <!-- condim 6: sliding, torsional and rolling friction on the pads -->
        <geom condim="6" friction="1.5 0.05 0.005" rgba="0.2 0.2 0.22 1"/>
        <joint type="slide" damping="5" armature="0.01" range="0 0.05"/>
        <position kp="200" dampratio="1" forcerange="-8 8" ctrlrange="0 0.05"/>
      </default>
    </default>
  </default>

  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.82 0.82 0.8" rgb2="0.7 0.7 0.68"
             width="256" height="256"/>
    <material name="floor" texture="grid" texrepeat="8 8"/>
    <material name="wood" rgba="0.62 0.46 0.3 1"/>
    <material name="stone" rgba="0.85 0.85 0.82 1"/>
  </asset>

  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" diffuse="0.8 0.8 0.8" castshadow="false"/>
    <light pos="1.5 -1.5 2.5" dir="-0.5 0.5 -1" diffuse="0.4 0.4 0.4" castshadow="false"/>
    <geom name="floor" type="plane" size="4 4 0.05" material="floor"/>

    <!-- Overview cameras for recordings (not the robot's). -->
    <camera name="overview" pos="0.15 1.5 1.55" xyaxes="-0.977 -0.212 0 0.100 -0.458 0.883" fovy="60"/>
    <camera name="behind" pos="-0.6 -1.3 1.7" xyaxes="0.814 -0.581 0 0.281 0.393 0.875" fovy="55"/>
    <camera name="top" pos="0.2 0.1 3.2" xyaxes="1 0 0 0 1 0" fovy="60"/>

    <!-- The named places (the .ini's): a site at each pose, x axis along its heading. -->
    <site name="place_home" pos="0 0 0.005" size="0.05" type="sphere" rgba="0.2 0.6 0.2 0.5"/>
    <site name="place_kitchen" pos="0.3 0 0.005" size="0.05" type="sphere" rgba="0.2 0.2 0.8 0.5"/>
    <site name="place_table" pos="-0.3 0.4 0.005" euler="0 0 1.5708" size="0.05" type="sphere"
          rgba="0.8 0.5 0.2 0.5"/>

    <!-- The kitchen counter: its front face at x = 0.54, its top at z = 0.70. -->
    <body name="counter" pos="0.79 0 0.35">
      <geom name="counter" type="box" size="0.25 0.9 0.35" material="stone"/>
    </body>
    <!-- Where a grasp with either arm is made: in front of the bottle's start, on the counter. -->
    <site name="grasp_pose" pos="0.7 0.25 0.8" size="0.01" rgba="1 0 0 0.3"/>

    <!-- The dining table, out of the way, behind and left of home. -->
    <body name="table" pos="-0.45 1.05 0">
      <geom name="table_top" type="box" pos="0 0 0.72" size="0.4 0.3 0.02" material="wood"/>
      <geom name="table_leg1" type="box" pos="0.35 0.25 0.35" size="0.02 0.02 0.35" material="wood"/>
      <geom name="table_leg2" type="box" pos="-0.35 0.25 0.35" size="0.02 0.02 0.35" material="wood"/>
      <geom name="table_leg3" type="box" pos="0.35 -0.25 0.35" size="0.02 0.02 0.35" material="wood"/>
      <geom name="table_leg4" type="box" pos="-0.35 -0.25 0.35" size="0.02 0.02 0.35" material="wood"/>
    </body>

    <!-- An obstacle (a mocap body: immovable, placed by the program). It waits out of
         the way, under the floor; the base_blocked fault puts it in the base's path. -->
    <body name="obstacle" mocap="true" pos="0 0 -2">
      <geom name="obstacle" type="box" size="0.05 0.35 0.2" rgba="0.8 0.25 0.2 1"/>
    </body>

    <!-- The bottle: 0.3 kg, radius 0.03, height 0.2 (its centre 0.10 above what it stands on). -->
    <body name="bottle" pos="0.7 0.25 0.8">
      <freejoint name="bottle"/>
      <geom name="bottle" type="cylinder" size="0.03 0.1" mass="0.3" contype="4" conaffinity="3" group="2"
            condim="6" friction="1 0.02 0.002" rgba="0.15 0.55 0.3 1"/>
    </body>

    <!-- ============================== the robot ============================== -->
    <!-- A planar base: slide x, slide y, hinge yaw (world frame), each a stiff position
         servo that carve/sim/controllers.py drives along a speed- and acceleration-limited
         path and then holds. The wheels are not modelled. -->
    <body name="base_x" childclass="robot">
      <joint name="base_x" type="slide" axis="1 0 0" damping="0" armature="0"/>
      <inertial pos="0 0 0" mass="0.1" diaginertia="0.001 0.001 0.001"/>
      <body name="base_y">
        <joint name="base_y" type="slide" axis="0 1 0" damping="0" armature="0"/>
        <inertial pos="0 0 0" mass="0.1" diaginertia="0.001 0.001 0.001"/>
        <body name="base" pos="0 0 0">
          <joint name="base_yaw" type="hinge" axis="0 0 1" damping="0" armature="0"/>
          <!-- base: radius 0.18, 0.22 high, 30 kg; it rides 1 cm above the floor -->
          <geom name="base" type="cylinder" pos="0 0 0.12" size="0.18 0.11" mass="30"/>
          <geom name="base_front" type="box" pos="0.15 0 0.2" size="0.02 0.06 0.02" rgba="0.9 0.6 0.1 1" mass="0.1"/>

          <!-- Torso on a lift (slide z, held at 0 by its servo). -->
          <body name="torso" pos="0 0 0.23">
            <joint name="torso_lift" type="slide" axis="0 0 1" range="0 0.1" damping="50"/>
            <geom name="torso" type="box" pos="0 0 0.4" size="0.08 0.13 0.4" mass="10"/>

            <!-- Head: a camera 1.2 m above the floor, looking forward and 40 degrees down. -->
            <body name="head" pos="0.02 0 0.88">
              <geom name="head" type="sphere" size="0.08" mass="1.5"/>
              <camera name="head_camera" pos="0.085 0 0.03" xyaxes="0 -1 0 0.643 0 0.766" fovy="70"/>
            </body>

            <!-- Left arm: the shoulder 0.20 m left of the base's centre, 0.97 m above the
                 floor (0.27 above the counter). Zero pose: the arm straight ahead.
                 Joints: shoulder pitch (y), yaw (z), roll (x); elbow (y); wrist roll (x),
                 pitch (y). Upper arm 0.25, forearm 0.22, wrist to grasp site 0.10.
                 gravcomp: gravity is compensated on every arm body. -->
            <body name="left_shoulder" pos="0 0.2 0.74" gravcomp="1">
              <joint name="left_shoulder_pitch" axis="0 1 0" range="-2.0 2.0"/>
              <geom type="sphere" size="0.045" mass="1"/>
              <body name="left_shoulder_yaw_link" gravcomp="1">
                <joint name="left_shoulder_yaw" axis="0 0 1" range="-1.2 1.6"/>
                <inertial pos="0 0 0" mass="0.3" diaginertia="0.001 0.001 0.001"/>
                <body name="left_upper_arm" gravcomp="1">
                  <joint name="left_shoulder_roll" axis="1 0 0" range="-1.6 1.6"/>
                  <geom type="capsule" fromto="0 0 0 0.25 0 0" size="0.035" mass="1.2"/>
                  <body name="left_forearm" pos="0.25 0 0" gravcomp="1">
                    <joint name="left_elbow" axis="0 1 0" range="-2.4 0.1"/>
                    <geom type="capsule" fromto="0 0 0 0.22 0 0" size="0.03" mass="0.8"/>
                    <body name="left_wrist" pos="0.22 0 0" gravcomp="1">
                      <joint name="left_wrist_roll" axis="1 0 0" range="-2.0 2.0"/>
                      <inertial pos="0 0 0" mass="0.2" diaginertia="0.0005 0.0005 0.0005"/>
                      <body name="left_hand" gravcomp="1">
                        <joint name="left_wrist_pitch" axis="0 1 0" range="-1.6 1.6"/>
                        <!-- palm: its front face 0.035 behind the grasp site -->
                        <geom name="left_palm" type="box" pos="0.05 0 0" size="0.015 0.07 0.02" mass="0.3"/>
                        <site name="left_grasp" pos="0.1 0 0" size="0.01" rgba="1 1 0 0.5"/>
                        <!-- parallel gripper: two pads that slide 0..0.05 toward each other;
                             open, their inner faces are 0.104 apart -->
                        <body name="left_finger_l" pos="0.1 0.06 0" gravcomp="1">
                          <joint name="left_finger_l" class="finger" axis="0 -1 0"/>
                          <geom name="left_finger_l" class="finger" type="box" size="0.03 0.008 0.018" mass="0.05"/>
                        </body>
                        <body name="left_finger_r" pos="0.1 -0.06 0" gravcomp="1">
                          <joint name="left_finger_r" class="finger" axis="0 1 0"/>
                          <geom name="left_finger_r" class="finger" type="box" size="0.03 0.008 0.018" mass="0.05"/>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>

            <!-- Right arm: the left one mirrored (0.20 m right of the base's centre). -->
            <body name="right_shoulder" pos="0 -0.2 0.74" gravcomp="1">
              <joint name="right_shoulder_pitch" axis="0 1 0" range="-2.0 2.0"/>
              <geom type="sphere" size="0.045" mass="1"/>
              <body name="right_shoulder_yaw_link" gravcomp="1">
                <joint name="right_shoulder_yaw" axis="0 0 1" range="-1.6 1.2"/>
                <inertial pos="0 0 0" mass="0.3" diaginertia="0.001 0.001 0.001"/>
                <body name="right_upper_arm" gravcomp="1">
                  <joint name="right_shoulder_roll" axis="1 0 0" range="-1.6 1.6"/>
                  <geom type="capsule" fromto="0 0 0 0.25 0 0" size="0.035" mass="1.2"/>
                  <body name="right_forearm" pos="0.25 0 0" gravcomp="1">
                    <joint name="right_elbow" axis="0 1 0" range="-2.4 0.1"/>
                    <geom type="capsule" fromto="0 0 0 0.22 0 0" size="0.03" mass="0.8"/>
                    <body name="right_wrist" pos="0.22 0 0" gravcomp="1">
                      <joint name="right_wrist_roll" axis="1 0 0" range="-2.0 2.0"/>
                      <inertial pos="0 0 0" mass="0.2" diaginertia="0.0005 0.0005 0.0005"/>
                      <body name="right_hand" gravcomp="1">
                        <joint name="right_wrist_pitch" axis="0 1 0" range="-1.6 1.6"/>
                        <geom name="right_palm" type="box" pos="0.05 0 0" size="0.015 0.07 0.02" mass="0.3"/>
                        <site name="right_grasp" pos="0.1 0 0" size="0.01" rgba="1 1 0 0.5"/>
                        <body name="right_finger_l" pos="0.1 0.06 0" gravcomp="1">
                          <joint name="right_finger_l" class="finger" axis="0 -1 0"/>
                          <geom name="right_finger_l" class="finger" type="box" size="0.03 0.008 0.018" mass="0.05"/>
                        </body>
                        <body name="right_finger_r" pos="0.1 -0.06 0" gravcomp="1">
                          <joint name="right_finger_r" class="finger" axis="0 1 0"/>
                          <geom name="right_finger_r" class="finger" type="box" size="0.03 0.008 0.018" mass="0.05"/>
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
  </worldbody>

  <actuator>
    <!-- Base servos: x, y [m] and yaw [rad] setpoints. Stiff (natural frequency about
         25 rad/s for the 46 kg robot), force-limited so that an obstacle stops them. -->
    <position name="base_x" joint="base_x" class="robot" kp="30000" dampratio="1" forcerange="-1200 1200"/>
    <position name="base_y" joint="base_y" class="robot" kp="30000" dampratio="1" forcerange="-1200 1200"/>
    <position name="base_yaw" joint="base_yaw" class="robot" kp="2000" dampratio="1" forcerange="-400 400"/>
    <position name="torso_lift" joint="torso_lift" class="robot" kp="20000" dampratio="1" forcerange="-800 800"/>

    <position name="left_shoulder_pitch" joint="left_shoulder_pitch" class="robot"/>
    <position name="left_shoulder_yaw" joint="left_shoulder_yaw" class="robot"/>
    <position name="left_shoulder_roll" joint="left_shoulder_roll" class="robot"/>
    <position name="left_elbow" joint="left_elbow" class="robot"/>
    <position name="left_wrist_roll" joint="left_wrist_roll" class="robot" kp="100"/>
    <position name="left_wrist_pitch" joint="left_wrist_pitch" class="robot" kp="100"/>
    <position name="left_finger_l" joint="left_finger_l" class="finger"/>
    <position name="left_finger_r" joint="left_finger_r" class="finger"/>

    <position name="right_shoulder_pitch" joint="right_shoulder_pitch" class="robot"/>
    <position name="right_shoulder_yaw" joint="right_shoulder_yaw" class="robot"/>
    <position name="right_shoulder_roll" joint="right_shoulder_roll" class="robot"/>
    <position name="right_elbow" joint="right_elbow" class="robot"/>
    <position name="right_wrist_roll" joint="right_wrist_roll" class="robot" kp="100"/>
    <position name="right_wrist_pitch" joint="right_wrist_pitch" class="robot" kp="100"/>
    <position name="right_finger_l" joint="right_finger_l" class="finger"/>
    <position name="right_finger_r" joint="right_finger_r" class="finger"/>
  </actuator>

  <!-- The rest pose: arms hanging, elbows a little bent, grippers open. -->
  <keyframe>
    <key name="rest"
         qpos="0.7 0.25 0.8 1 0 0 0
               0 0 0  0
               1.45 0 0 -0.35 0 0.2 0 0
               1.45 0 0 -0.35 0 0.2 0 0"
         ctrl="0 0 0 0  1.45 0 0 -0.35 0 0.2 0 0  1.45 0 0 -0.35 0 0.2 0 0"/>
  </keyframe>
</mujoco>
