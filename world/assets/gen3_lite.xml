<!--
  Kinova Gen3 Lite (6-DoF) with the Gen3 Lite 2F gripper: pga's own MJCF.

  Kinematics and inertials are copied from the published ros2_kortex URDF
  (kortex_description/robots/gen3_lite.urdf, saved beside shared/ref/gen3_lite.md):
  every body's `pos` and `euler` are the URDF joint origin xyz / rpy verbatim
  (eulerseq="XYZ" is the URDF's fixed-axis roll-pitch-yaw), every arm joint turns about
  its local +z, and the <inertial> elements are the URDF link inertials.
  Joint ranges are the ros2_control command limits (joint_2 upper 2.36 instead of 2.69).

  Geometry is primitive (capsules and boxes) sized to the published link lengths; the
  STL meshes are not needed. The gripper is modelled as two coupled slide fingers whose
  pad gap follows the published gap curve through world/gripper.py (0 rad = 111.6 mm open,
  pads touch near 0.78 rad); the actuator `gripper` commands one finger's slide [m].

  Collision bits: arm geoms have contype 2 / conaffinity 1, so the arm never collides with
  itself but does collide with the table and objects (contype 1 / conaffinity 1).
  See docs/world.md for the derivation.
-->
<mujoco model="gen3_lite">
  <compiler angle="radian" eulerseq="XYZ" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast" cone="elliptic" impratio="10"/>

  <default>
    <default class="gen3_lite">
      <joint axis="0 0 1" armature="0.05" damping="0.5"/>
      <position kp="300" dampratio="1"/>
      <default class="visual">
        <geom type="capsule" contype="0" conaffinity="0" group="2" rgba="0.80 0.82 0.82 1"/>
      </default>
      <default class="collision">
        <geom type="capsule" contype="2" conaffinity="1" group="3" rgba="0.8 0.2 0.2 0.3"/>
      </default>
      <default class="finger">
        <joint type="slide" axis="0 1 0" range="0 0.0558" armature="0.01" damping="2"/>
        <geom type="box" contype="2" conaffinity="1" group="2" condim="4" friction="1.5 0.02 0.001"
              solref="0.004 1" solimp="0.95 0.99 0.001" priority="1" rgba="0.15 0.15 0.16 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="base_link" childclass="gen3_lite">
      <inertial pos="0.00244324 0.00015573 0.08616742" mass="1.14608471"
                fullinertia="0.00335854 0.003311 0.00077158 3.9e-7 0.00010989 1.91e-6"/>
      <geom class="visual" type="cylinder" size="0.05 0.064" pos="0 0 0.064"/>
      <geom class="collision" type="cylinder" size="0.05 0.064" pos="0 0 0.064"/>

      <body name="shoulder_link" pos="0 0 0.12825" gravcomp="1">
        <inertial pos="2.477e-05 0.02213531 0.09937686" mass="0.95974404"
                  fullinertia="0.00165947 0.00140355 0.00089493 2e-8 3.6e-7 0.00034927"/>
        <joint name="joint_1" range="-2.69 2.69" actuatorfrcrange="-10 10"/>
        <geom class="visual" fromto="0 0 0.01 0 0 0.115" size="0.045"/>
        <geom class="collision" fromto="0 0 0.01 0 0 0.115" size="0.045"/>

        <body name="arm_link" pos="0 -0.03 0.115" euler="1.5708 0 0" gravcomp="1">
          <inertial pos="0.02998299 0.21154808 0.0453031" mass="1.17756164"
                    fullinertia="0.01149277 0.00102851 0.01133492 1e-6 1.6e-7 0.00140765"/>
          <joint name="joint_2" range="-2.69 2.36" actuatorfrcrange="-14 14"/>
          <geom class="visual" fromto="0 0 0.03 0 0.28 0.03" size="0.04"/>
          <geom class="collision" fromto="0 0.04 0.03 0 0.24 0.03" size="0.04"/>

          <body name="forearm_link" pos="0 0.28 0" euler="-3.1416 0 0" gravcomp="1">
            <inertial pos="0.0301559 0.09502206 0.0073555" mass="0.59767669"
                      fullinertia="0.00163256 0.00029798 0.00169091 7.11e-6 1.54e-6 9.587e-5"/>
            <joint name="joint_3" range="-2.69 2.69" actuatorfrcrange="-10 10"/>
            <geom class="visual" fromto="0 0 -0.02 0 -0.14 0.0" size="0.035"/>
            <geom class="collision" fromto="0 -0.04 -0.015 0 -0.13 0.0" size="0.035"/>

            <body name="lower_wrist_link" pos="0 -0.14 0.02" euler="1.5708 0 0" gravcomp="1">
              <inertial pos="0.00575149 0.01000443 0.08719207" mass="0.52693412"
                        fullinertia="0.00069098 0.00078519 0.00034115 2.4e-7 0.00016483 7.4e-7"/>
              <joint name="joint_4" range="-2.59 2.59" actuatorfrcrange="-7 7"/>
              <geom class="visual" fromto="0 0 0.02 0 0 0.105" size="0.032"/>
              <geom class="collision" fromto="0 0 0.03 0 0 0.095" size="0.032"/>

              <body name="upper_wrist_link" pos="0.0285 0 0.105" euler="0 1.5708 0" gravcomp="1">
                <inertial pos="0.08056517 0.00980409 0.01872799" mass="0.58097325"
                          fullinertia="0.00021268 0.00106371 0.00108465 5.21e-6 2.91e-6 1.1e-7"/>
                <joint name="joint_5" range="-2.57 2.57" actuatorfrcrange="-7 7"/>
                <geom class="visual" fromto="0 0 0 -0.09 0 0.0285" size="0.03"/>
                <geom class="collision" fromto="-0.02 0 0.005 -0.08 0 0.02" size="0.03"/>

                <body name="end_effector_link" pos="-0.105 0 0.0285" euler="0 -1.5708 0" gravcomp="1">
                  <joint name="joint_6" range="-2.59 2.59" actuatorfrcrange="-7 7"/>
                  <site name="flange" size="0.005" rgba="0 0 1 1" group="4"/>
                  <site name="tcp" pos="0 0 0.130" euler="0 0 1.57079632679" size="0.006"
                        rgba="1 0.5 0 1" group="4"/>

                  <body name="gripper_base_link" gravcomp="1">
                    <inertial pos="4.03e-06 1.08e-05 0.041397" mass="0.1395"
                              fullinertia="0.00011614 0.00010327 9.707e-5 1e-8 4e-8 0"/>
                    <geom name="grip_body" class="visual" type="box" size="0.033 0.045 0.036"
                          pos="0 0 0.036" rgba="0.2 0.2 0.22 1"/>
                    <geom name="grip_body_collision" class="collision" type="box"
                          size="0.033 0.045 0.036" pos="0 0 0.036"/>

                    <!-- Right finger: pivot side y = -0.0305 in the URDF; slides +y to close. -->
                    <body name="right_finger" gravcomp="1">
                      <inertial pos="0 -0.06 0.11" mass="0.029133" diaginertia="1.2e-5 1.2e-5 3e-6"/>
                      <joint name="right_finger_joint" class="finger"/>
                      <geom name="right_finger_link" class="finger" size="0.011 0.005 0.0175"
                            pos="0 -0.0608 0.0925"/>
                      <geom name="right_pad" class="finger" size="0.011 0.005 0.0225"
                            pos="0 -0.0608 0.1325" rgba="0.05 0.05 0.05 1"/>
                    </body>
                    <!-- Left finger: mirror image, slides -y to close; coupled by equality. -->
                    <body name="left_finger" gravcomp="1">
                      <inertial pos="0 0.06 0.11" mass="0.029133" diaginertia="1.2e-5 1.2e-5 3e-6"/>
                      <joint name="left_finger_joint" class="finger" axis="0 -1 0"/>
                      <geom name="left_finger_link" class="finger" size="0.011 0.005 0.0175"
                            pos="0 0.0608 0.0925"/>
                      <geom name="left_pad" class="finger" size="0.011 0.005 0.0225"
                            pos="0 0.0608 0.1325" rgba="0.05 0.05 0.05 1"/>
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

  <contact>
    <exclude body1="gripper_base_link" body2="right_finger"/>
    <exclude body1="gripper_base_link" body2="left_finger"/>
    <exclude body1="right_finger" body2="left_finger"/>
  </contact>

  <equality>
    <joint joint1="left_finger_joint" joint2="right_finger_joint" polycoef="0 1 0 0 0"
           solref="0.005 1"/>
  </equality>

  <actuator>
    <position name="joint_1" class="gen3_lite" joint="joint_1" ctrlrange="-2.69 2.69" forcerange="-10 10"/>
    <position name="joint_2" class="gen3_lite" joint="joint_2" ctrlrange="-2.69 2.36" forcerange="-14 14"/>
    <position name="joint_3" class="gen3_lite" joint="joint_3" ctrlrange="-2.69 2.69" forcerange="-10 10"/>
    <position name="joint_4" class="gen3_lite" joint="joint_4" ctrlrange="-2.59 2.59" forcerange="-7 7" kp="100"/>
    <position name="joint_5" class="gen3_lite" joint="joint_5" ctrlrange="-2.57 2.57" forcerange="-7 7" kp="100"/>
    <position name="joint_6" class="gen3_lite" joint="joint_6" ctrlrange="-2.59 2.59" forcerange="-7 7" kp="100"/>
    <position name="gripper" class="gen3_lite" joint="right_finger_joint" ctrlrange="0 0.0558"
              forcerange="-40 40" kp="1500"/>
  </actuator>

  <keyframe>
    <!-- Folded back over the base, tool pointing down: bent (not the singular q = 0) and
         out of the table camera's view of the work area. -->
    <key name="home" qpos="0 1.6 2.2 1.5708 2.5 0 0 0" ctrl="0 1.6 2.2 1.5708 2.5 0 0"/>
  </keyframe>
</mujoco>
