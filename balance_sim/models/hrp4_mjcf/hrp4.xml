<!--
  HRP-4-class humanoid for balance-sim, written by the balance-sim authors from
  public figures (see README.md in this folder for which numbers are published
  and which are our estimates). Primitive geometry only; no file of another
  project is copied here.

  Conventions
  - Units SI, angles in radians (the published ranges in degrees are in the
    comments), world z up.
  - Joint order of the bodies = balance_sim/robot/robots/hrp4.py JOINTS = qpos[7:] =
    ctrl order: right leg, left leg, CHEST_P/Y, NECK_Y/P, right arm, left arm.
  - Every body has an explicit <inertial> and inertiafromgeom="false", so a
    parser that ignores geoms (pinocchio) gets the same masses and CoMs as
    MuJoCo.
  - Only the sole and palm geoms can collide (contype 1, conaffinity 2); the
    world geoms of scene.xml use contype 2, conaffinity 1. Robot geoms never
    collide with each other.
  - Site frames (all aligned with their body, identity orientation):
      r_sole / l_sole  at the sole centre, on the sole's bottom face:
                       x forward, z up = contact normal into the robot.
      r_palm / l_palm  0.09 below WRIST_R on the hand axis, on the face of the
                       palm pad: x = the hand's x, z along the hand towards the
                       wrist = contact normal into the robot.
      *ForceSensor     the force/torque sensor sites: feet at the sole centre,
                       hands 0.04435 below WRIST_R. MuJoCo reports in these
                       frames the force and torque that the parent body exerts
                       on the sensor's body (foot or palm); the plant turns them
                       into contact wrenches (see balance_sim/sim/plant.py).
      imu              on the waist, aligned with the waist.
-->
<mujoco model="hrp4">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>

  <default>
    <!-- Joint servos. HRP-4 is position controlled (published); its gains and
         torque limits are not published, so these are our choices:
         kp: a throwaway model with these numbers stood for 5 s at time steps
         1-5 ms (legs and waist kp 3000, arms kp 800 / kv 15, wrists and neck
         kp 150). kv of the legs and waist: 100, not the throwaway's 30: the
         whole body pitching on its ankle, knee and hip servos (about 23 kg m^2
         on kp 3000) has a damping ratio of 0.06 with kv 30 and kept creeping
         1.4 mm over 4 s of standing; with kv 100 it settles within 0.5 s.
         kv of the wrists and neck (3) gives about critical damping with their
         armature.
         armature: stands in for the reflected rotor inertia of a harmonic
         drive joint (order 0.1 kg m^2 for a 100:1 reduction); it is what keeps
         the stiff gains stable with the explicit position term.
         damping: a small joint friction (N m s/rad), our estimate.
         forcerange: our estimate of the peak joint torques, a few times the
         static load at half-sitting (knee about 25 N m) and with the hand
         pushing 60 N (shoulder about 20 N m). -->
    <default class="leg">
      <joint armature="0.1" damping="1.0"/>
      <position kp="3000" kv="100" forcerange="-250 250" inheritrange="1"/>
    </default>
    <default class="waist">
      <joint armature="0.1" damping="1.0"/>
      <position kp="3000" kv="100" forcerange="-150 150" inheritrange="1"/>
    </default>
    <default class="arm">
      <joint armature="0.05" damping="0.5"/>
      <position kp="800" kv="15" forcerange="-80 80" inheritrange="1"/>
    </default>
    <default class="wrist">
      <joint armature="0.02" damping="0.2"/>
      <position kp="150" kv="3" forcerange="-20 20" inheritrange="1"/>
    </default>
    <default class="neck">
      <joint armature="0.02" damping="0.2"/>
      <position kp="150" kv="3" forcerange="-20 20" inheritrange="1"/>
    </default>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="1" rgba="0.75 0.75 0.8 1"/>
    </default>
    <!-- Contact geoms. Their friction and solref apply only against a geom of
         the same priority: the world geoms of scene.xml have priority 1 and so
         set the contact's friction, solref and solimp (a scenario setting). -->
    <default class="sole">
      <geom contype="1" conaffinity="2" condim="3" friction="1.0 0.005 0.0001"
            solref="0.005 1" group="2" rgba="0.2 0.2 0.25 1"/>
    </default>
    <default class="palm">
      <geom contype="1" conaffinity="2" condim="3" friction="1.0 0.005 0.0001"
            group="2" rgba="0.2 0.2 0.25 1"/>
    </default>
    <default class="contact_site">
      <site group="4" rgba="0.9 0.2 0.2 0.5"/>
    </default>
    <default class="sensor_site">
      <site type="sphere" size="0.008" group="4" rgba="0.2 0.9 0.2 1"/>
    </default>
  </default>

  <worldbody>
    <!-- The robot is the first body under worldbody (mink's ComTask reads
         subtree_com of body 1). -->
    <body name="body" pos="-0.0366 0 0.7470">
      <freejoint name="root"/>
      <!-- Waist: published mass 6.93 kg and inertia (0.058, 0.029, 0.055); we add
           the 0.97 kg of batteries that the published link masses leave out of
           the published 39 kg total (sum of links 38.03 kg), at the waist's CoM.
           CoM position: our estimate. Inertia scaled by 7.90 / 6.93. -->
      <inertial mass="7.90" pos="-0.01 0 0.05" diaginertia="0.0661 0.0331 0.0627"/>
      <geom class="visual" type="box" size="0.09 0.12 0.07" pos="-0.01 0 0.05"/>
      <site name="imu" class="sensor_site" pos="-0.0325 0 0.1095"/>  <!-- published -->

      <body name="R_HIP_Y_LINK" pos="0 -0.0875 0">
        <inertial mass="1.14" pos="0 0 0.05" diaginertia="0.001558 0.0019 0.001558"/>  <!-- published mass; CoM and inertia: our estimate (box 0.10 x 0.08 x 0.10 above the hip) -->
        <joint name="R_HIP_Y" class="leg" axis="0 0 1" range="-0.785398 0.785398"/>  <!-- -45 .. 45 deg -->
        <geom class="visual" type="cylinder" size="0.04 0.04" pos="0 0 0.05"/>
        <body name="R_HIP_R_LINK">
          <inertial mass="0.58" pos="0 0 0" diaginertia="0.000618667 0.000618667 0.000618667"/>  <!-- published mass; inertia: our estimate (box 0.08) -->
          <joint name="R_HIP_R" class="leg" axis="1 0 0" range="-0.436332 0.436332"/>  <!-- -25 .. 25 deg -->
          <geom class="visual" type="cylinder" size="0.04 0.04" euler="0 1.5708 0"/>
          <body name="R_HIP_P_LINK">
            <inertial mass="2.06" pos="0 0.009525 -0.19" diaginertia="0.0316 0.0307 0.0028"/>  <!-- published mass, inertia and CoM depth (0.19 below the hip) -->
            <joint name="R_HIP_P" class="leg" axis="0 1 0" range="-1.343904 0.418879"/>  <!-- -77 .. 24 deg -->
            <geom class="visual" type="capsule" size="0.05" fromto="0 0 -0.03 0 0.01905 -0.33"/>
            <body name="R_KNEE_P_LINK" pos="0 0.01905 -0.358">
              <inertial mass="2.08" pos="0 0 -0.15" diaginertia="0.019 0.0194 0.0019"/>  <!-- published mass, inertia and CoM depth (0.15 below the knee) -->
              <joint name="R_KNEE_P" class="leg" axis="0 1 0" range="0.012217 2.176426"/>  <!-- 0.7 .. 124.7 deg -->
              <geom class="visual" type="capsule" size="0.045" fromto="0 0 0 0 0 -0.31"/>
              <body name="R_ANKLE_P_LINK" pos="0 0 -0.34115">
                <inertial mass="0.27" pos="0 0 0" diaginertia="0.0001125 0.0001125 0.0001125"/>  <!-- published mass; inertia: our estimate (box 0.05) -->
                <joint name="R_ANKLE_P" class="leg" axis="0 1 0" range="-0.989602 0.267035"/>  <!-- -56.7 .. 15.3 deg -->
                <geom class="visual" type="cylinder" size="0.03 0.035" euler="1.5708 0 0"/>
                <body name="R_ANKLE_R_LINK">
                  <inertial mass="0.72" pos="0.01 0 -0.045" diaginertia="0.000678 0.000894 0.000984"/>  <!-- published mass; CoM and inertia: our estimate (box 0.10 x 0.08 x 0.07 between ankle and sole) -->
                  <joint name="R_ANKLE_R" class="leg" axis="1 0 0" range="-0.593412 0.593412"/>  <!-- -34 .. 34 deg -->
                  <geom class="visual" type="box" size="0.05 0.04 0.03" pos="0.01 0 -0.05"/>
                  <!-- Foot: its own body below the ankle-roll link, so that the force sensor
                       (site at the sole centre) measures the load from the leg on the foot. -->
                  <body name="R_FOOT_LINK" pos="0.015 -0.01 -0.093">
                    <inertial mass="0.58" pos="0 0 0.012" diaginertia="0.000950668 0.00281421 0.00370446"/>  <!-- published mass; CoM and inertia: our estimate (plate 0.24 x 0.138 x 0.025) -->
                    <geom name="r_sole_geom" class="sole" type="box" size="0.12 0.069 0.0125" pos="0 0 0.0125"/>
                    <site name="r_sole" class="contact_site" type="box" size="0.12 0.069 0.001"/>
                    <site name="RightFootForceSensor" class="sensor_site"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <body name="L_HIP_Y_LINK" pos="0 0.0875 0">
        <inertial mass="1.14" pos="0 0 0.05" diaginertia="0.001558 0.0019 0.001558"/>  <!-- published mass; CoM and inertia: our estimate (box 0.10 x 0.08 x 0.10 above the hip) -->
        <joint name="L_HIP_Y" class="leg" axis="0 0 1" range="-0.785398 0.785398"/>  <!-- -45 .. 45 deg -->
        <geom class="visual" type="cylinder" size="0.04 0.04" pos="0 0 0.05"/>
        <body name="L_HIP_R_LINK">
          <inertial mass="0.58" pos="0 0 0" diaginertia="0.000618667 0.000618667 0.000618667"/>  <!-- published mass; inertia: our estimate (box 0.08) -->
          <joint name="L_HIP_R" class="leg" axis="1 0 0" range="-0.436332 0.436332"/>  <!-- -25 .. 25 deg -->
          <geom class="visual" type="cylinder" size="0.04 0.04" euler="0 1.5708 0"/>
          <body name="L_HIP_P_LINK">
            <inertial mass="2.06" pos="0 -0.009525 -0.19" diaginertia="0.0316 0.0307 0.0028"/>  <!-- published mass, inertia and CoM depth (0.19 below the hip) -->
            <joint name="L_HIP_P" class="leg" axis="0 1 0" range="-1.343904 0.418879"/>  <!-- -77 .. 24 deg -->
            <geom class="visual" type="capsule" size="0.05" fromto="0 0 -0.03 0 -0.01905 -0.33"/>
            <body name="L_KNEE_P_LINK" pos="0 -0.01905 -0.358">
              <inertial mass="2.08" pos="0 0 -0.15" diaginertia="0.019 0.0194 0.0019"/>  <!-- published mass, inertia and CoM depth (0.15 below the knee) -->
              <joint name="L_KNEE_P" class="leg" axis="0 1 0" range="0.012217 2.176426"/>  <!-- 0.7 .. 124.7 deg -->
              <geom class="visual" type="capsule" size="0.045" fromto="0 0 0 0 0 -0.31"/>
              <body name="L_ANKLE_P_LINK" pos="0 0 -0.34115">
                <inertial mass="0.27" pos="0 0 0" diaginertia="0.0001125 0.0001125 0.0001125"/>  <!-- published mass; inertia: our estimate (box 0.05) -->
                <joint name="L_ANKLE_P" class="leg" axis="0 1 0" range="-0.989602 0.267035"/>  <!-- -56.7 .. 15.3 deg -->
                <geom class="visual" type="cylinder" size="0.03 0.035" euler="1.5708 0 0"/>
                <body name="L_ANKLE_R_LINK">
                  <inertial mass="0.72" pos="0.01 0 -0.045" diaginertia="0.000678 0.000894 0.000984"/>  <!-- published mass; CoM and inertia: our estimate (box 0.10 x 0.08 x 0.07 between ankle and sole) -->
                  <joint name="L_ANKLE_R" class="leg" axis="1 0 0" range="-0.593412 0.593412"/>  <!-- -34 .. 34 deg -->
                  <geom class="visual" type="box" size="0.05 0.04 0.03" pos="0.01 0 -0.05"/>
                  <!-- Foot: its own body below the ankle-roll link, so that the force sensor
                       (site at the sole centre) measures the load from the leg on the foot. -->
                  <body name="L_FOOT_LINK" pos="0.015 0.01 -0.093">
                    <inertial mass="0.58" pos="0 0 0.012" diaginertia="0.000950668 0.00281421 0.00370446"/>  <!-- published mass; CoM and inertia: our estimate (plate 0.24 x 0.138 x 0.025) -->
                    <geom name="l_sole_geom" class="sole" type="box" size="0.12 0.069 0.0125" pos="0 0 0.0125"/>
                    <site name="l_sole" class="contact_site" type="box" size="0.12 0.069 0.001"/>
                    <site name="LeftFootForceSensor" class="sensor_site"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <body name="CHEST_P_LINK" pos="0.01 0 0.197">
        <inertial mass="1.24" pos="0 0 0" diaginertia="0.0021 0.0021 0.0021"/>  <!-- published mass; inertia: our estimate (box 0.1) -->
        <joint name="CHEST_P" class="waist" axis="0 1 0" range="-0.209440 0.523599"/>  <!-- -12 .. 30 deg -->
        <geom class="visual" type="cylinder" size="0.05 0.05" euler="1.5708 0 0"/>
        <body name="torso">
          <!-- published mass, inertia and CoM height (0.20 above the chest joint) -->
          <inertial mass="6.67" pos="-0.02 0 0.20" diaginertia="0.067 0.055 0.043"/>
          <joint name="CHEST_Y" class="waist" axis="0 0 1" range="-0.610865 0.610865"/>  <!-- -35 .. 35 deg -->
          <geom class="visual" type="box" size="0.1 0.13 0.16" pos="-0.03 0 0.22"/>
          <body name="NECK_Y_LINK" pos="-0.04 0 0.434">
            <inertial mass="0.41" pos="0 0 -0.02" diaginertia="0.0004 0.0004 0.0003"/>  <!-- published mass; inertia: our estimate -->
            <joint name="NECK_Y" class="neck" axis="0 0 1" range="-1.221730 1.221730"/>  <!-- -70 .. 70 deg -->
            <geom class="visual" type="cylinder" size="0.03 0.03" pos="0 0 -0.03"/>
            <body name="NECK_P_LINK">
              <!-- head: published mass; CoM and inertia: our estimate. The box top is
                   0.087 above the neck joint, which makes the standing height 1.51 m
                   (published). -->
              <inertial mass="0.22" pos="0.01 0 0.03" diaginertia="0.0007 0.0007 0.0006"/>
              <joint name="NECK_P" class="neck" axis="0 1 0" range="-0.523599 0.436332"/>  <!-- -30 .. 25 deg -->
              <geom class="visual" type="box" size="0.075 0.065 0.07" pos="0.01 0 0.017"/>
            </body>
          </body>

          <body name="R_SHOULDER_P_LINK" pos="-0.04 -0.17 0.285">
            <inertial mass="0.42" pos="0 0 0" diaginertia="0.000343 0.000343 0.000343"/>  <!-- published mass; inertia: our estimate (box 0.07) -->
            <joint name="R_SHOULDER_P" class="arm" axis="0 1 0" range="-2.565634 1.047198"/>  <!-- -147 .. 60 deg -->
            <geom class="visual" type="cylinder" size="0.04 0.035" euler="1.5708 0 0"/>
            <body name="R_SHOULDER_R_LINK">
              <inertial mass="0.52" pos="0 0 -0.03" diaginertia="0.000489667 0.000489667 0.000424667"/>  <!-- published mass; CoM and inertia: our estimate (box 0.07 x 0.07 x 0.08) -->
              <joint name="R_SHOULDER_R" class="arm" axis="1 0 0" range="-1.553343 0.174533"/>  <!-- -89 .. 10 deg -->
              <body name="R_SHOULDER_Y_LINK">
                <inertial mass="1.09" pos="0 0 -0.14" diaginertia="0.005668 0.005668 0.000872"/>  <!-- published mass; CoM and inertia: our estimate (cylinder r 0.04, 0.24 long) -->
                <joint name="R_SHOULDER_Y" class="arm" axis="0 0 1" range="-1.605703 1.605703"/>  <!-- -92 .. 92 deg -->
                <geom class="visual" type="capsule" size="0.04" fromto="0 0 -0.03 0 0 -0.25"/>
                <body name="R_ELBOW_P_LINK" pos="0 0 -0.283">
                  <inertial mass="0.66" pos="0 0 -0.03" diaginertia="0.0006215 0.0006215 0.000539"/>  <!-- published mass; CoM and inertia: our estimate (box 0.07 x 0.07 x 0.08) -->
                  <joint name="R_ELBOW_P" class="arm" axis="0 1 0" range="-2.146755 0.034907"/>  <!-- -123 .. 2 deg -->
                  <geom class="visual" type="cylinder" size="0.035 0.035" euler="1.5708 0 0"/>
                  <body name="R_WRIST_Y_LINK">
                    <inertial mass="0.38" pos="0 0 -0.12" diaginertia="0.00138304 0.00138304 0.00023275"/>  <!-- published mass; CoM and inertia: our estimate (cylinder r 0.035, 0.20 long) -->
                    <joint name="R_WRIST_Y" class="wrist" axis="0 0 1" range="-1.605703 1.605703"/>  <!-- -92 .. 92 deg -->
                    <geom class="visual" type="capsule" size="0.035" fromto="0 0 -0.03 0 0 -0.21"/>
                    <body name="R_WRIST_P_LINK" pos="0 0 -0.234">
                      <inertial mass="0.25" pos="0 0 0" diaginertia="0.000104167 0.000104167 0.000104167"/>  <!-- published mass; inertia: our estimate (box 0.05) -->
                      <joint name="R_WRIST_P" class="wrist" axis="0 1 0" range="-0.715585 0.715585"/>  <!-- -41 .. 41 deg -->
                      <geom class="visual" type="cylinder" size="0.03 0.03" euler="1.5708 0 0"/>
                      <body name="R_WRIST_R_LINK">
                        <inertial mass="0.39" pos="0 0 -0.022" diaginertia="0.00017992 0.00027092 0.000325"/>  <!-- published hand mass; CoM and inertia: our estimate (box 0.08 x 0.06 x 0.044 above the sensor) -->
                        <joint name="R_WRIST_R" class="wrist" axis="1 0 0" range="-1.605703 1.605703"/>  <!-- -92 .. 92 deg -->
                        <geom class="visual" type="box" size="0.04 0.03 0.022" pos="0 0 -0.022"/>
                        <!-- Palm: its own body below the wrist, at the hand force sensor (0.04435 below
                             WRIST_R, published); the palm contact frame is 0.09 below WRIST_R (published). -->
                        <body name="R_PALM_LINK" pos="0 0 -0.04435">
                          <inertial mass="0.14" pos="0 0 -0.025" diaginertia="6.5625e-05 9.82917e-05 0.000116667"/>  <!-- published finger mass; CoM and inertia: our estimate -->
                          <site name="RightHandForceSensor" class="sensor_site"/>
                          <geom class="visual" type="box" size="0.04 0.03 0.0125" pos="0 0 -0.0125"/>
                          <geom name="r_palm_geom" class="palm" type="box" size="0.04 0.03 0.01" pos="0 0 -0.03565"/>
                          <site name="r_palm" class="contact_site" type="box" size="0.04 0.03 0.001" pos="0 0 -0.04565"/>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>

          <body name="L_SHOULDER_P_LINK" pos="-0.04 0.17 0.285">
            <inertial mass="0.42" pos="0 0 0" diaginertia="0.000343 0.000343 0.000343"/>  <!-- published mass; inertia: our estimate (box 0.07) -->
            <joint name="L_SHOULDER_P" class="arm" axis="0 1 0" range="-2.565634 1.047198"/>  <!-- -147 .. 60 deg -->
            <geom class="visual" type="cylinder" size="0.04 0.035" euler="1.5708 0 0"/>
            <body name="L_SHOULDER_R_LINK">
              <inertial mass="0.52" pos="0 0 -0.03" diaginertia="0.000489667 0.000489667 0.000424667"/>  <!-- published mass; CoM and inertia: our estimate (box 0.07 x 0.07 x 0.08) -->
              <joint name="L_SHOULDER_R" class="arm" axis="1 0 0" range="-0.174533 1.553343"/>  <!-- -10 .. 89 deg -->
              <body name="L_SHOULDER_Y_LINK">
                <inertial mass="1.09" pos="0 0 -0.14" diaginertia="0.005668 0.005668 0.000872"/>  <!-- published mass; CoM and inertia: our estimate (cylinder r 0.04, 0.24 long) -->
                <joint name="L_SHOULDER_Y" class="arm" axis="0 0 1" range="-1.605703 1.605703"/>  <!-- -92 .. 92 deg -->
                <geom class="visual" type="capsule" size="0.04" fromto="0 0 -0.03 0 0 -0.25"/>
                <body name="L_ELBOW_P_LINK" pos="0 0 -0.283">
                  <inertial mass="0.66" pos="0 0 -0.03" diaginertia="0.0006215 0.0006215 0.000539"/>  <!-- published mass; CoM and inertia: our estimate (box 0.07 x 0.07 x 0.08) -->
                  <joint name="L_ELBOW_P" class="arm" axis="0 1 0" range="-2.146755 0.034907"/>  <!-- -123 .. 2 deg -->
                  <geom class="visual" type="cylinder" size="0.035 0.035" euler="1.5708 0 0"/>
                  <body name="L_WRIST_Y_LINK">
                    <inertial mass="0.38" pos="0 0 -0.12" diaginertia="0.00138304 0.00138304 0.00023275"/>  <!-- published mass; CoM and inertia: our estimate (cylinder r 0.035, 0.20 long) -->
                    <joint name="L_WRIST_Y" class="wrist" axis="0 0 1" range="-1.605703 1.605703"/>  <!-- -92 .. 92 deg -->
                    <geom class="visual" type="capsule" size="0.035" fromto="0 0 -0.03 0 0 -0.21"/>
                    <body name="L_WRIST_P_LINK" pos="0 0 -0.234">
                      <inertial mass="0.25" pos="0 0 0" diaginertia="0.000104167 0.000104167 0.000104167"/>  <!-- published mass; inertia: our estimate (box 0.05) -->
                      <joint name="L_WRIST_P" class="wrist" axis="0 1 0" range="-0.715585 0.715585"/>  <!-- -41 .. 41 deg -->
                      <geom class="visual" type="cylinder" size="0.03 0.03" euler="1.5708 0 0"/>
                      <body name="L_WRIST_R_LINK">
                        <inertial mass="0.39" pos="0 0 -0.022" diaginertia="0.00017992 0.00027092 0.000325"/>  <!-- published hand mass; CoM and inertia: our estimate (box 0.08 x 0.06 x 0.044 above the sensor) -->
                        <joint name="L_WRIST_R" class="wrist" axis="1 0 0" range="-1.605703 1.605703"/>  <!-- -92 .. 92 deg -->
                        <geom class="visual" type="box" size="0.04 0.03 0.022" pos="0 0 -0.022"/>
                        <!-- Palm: its own body below the wrist, at the hand force sensor (0.04435 below
                             WRIST_R, published); the palm contact frame is 0.09 below WRIST_R (published). -->
                        <body name="L_PALM_LINK" pos="0 0 -0.04435">
                          <inertial mass="0.14" pos="0 0 -0.025" diaginertia="6.5625e-05 9.82917e-05 0.000116667"/>  <!-- published finger mass; CoM and inertia: our estimate -->
                          <site name="LeftHandForceSensor" class="sensor_site"/>
                          <geom class="visual" type="box" size="0.04 0.03 0.0125" pos="0 0 -0.0125"/>
                          <geom name="l_palm_geom" class="palm" type="box" size="0.04 0.03 0.01" pos="0 0 -0.03565"/>
                          <site name="l_palm" class="contact_site" type="box" size="0.04 0.03 0.001" pos="0 0 -0.04565"/>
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
    <position name="R_HIP_Y" joint="R_HIP_Y" class="leg"/>
    <position name="R_HIP_R" joint="R_HIP_R" class="leg"/>
    <position name="R_HIP_P" joint="R_HIP_P" class="leg"/>
    <position name="R_KNEE_P" joint="R_KNEE_P" class="leg"/>
    <position name="R_ANKLE_P" joint="R_ANKLE_P" class="leg"/>
    <position name="R_ANKLE_R" joint="R_ANKLE_R" class="leg"/>
    <position name="L_HIP_Y" joint="L_HIP_Y" class="leg"/>
    <position name="L_HIP_R" joint="L_HIP_R" class="leg"/>
    <position name="L_HIP_P" joint="L_HIP_P" class="leg"/>
    <position name="L_KNEE_P" joint="L_KNEE_P" class="leg"/>
    <position name="L_ANKLE_P" joint="L_ANKLE_P" class="leg"/>
    <position name="L_ANKLE_R" joint="L_ANKLE_R" class="leg"/>
    <position name="CHEST_P" joint="CHEST_P" class="waist"/>
    <position name="CHEST_Y" joint="CHEST_Y" class="waist"/>
    <position name="NECK_Y" joint="NECK_Y" class="neck"/>
    <position name="NECK_P" joint="NECK_P" class="neck"/>
    <position name="R_SHOULDER_P" joint="R_SHOULDER_P" class="arm"/>
    <position name="R_SHOULDER_R" joint="R_SHOULDER_R" class="arm"/>
    <position name="R_SHOULDER_Y" joint="R_SHOULDER_Y" class="arm"/>
    <position name="R_ELBOW_P" joint="R_ELBOW_P" class="arm"/>
    <position name="R_WRIST_Y" joint="R_WRIST_Y" class="wrist"/>
    <position name="R_WRIST_P" joint="R_WRIST_P" class="wrist"/>
    <position name="R_WRIST_R" joint="R_WRIST_R" class="wrist"/>
    <position name="L_SHOULDER_P" joint="L_SHOULDER_P" class="arm"/>
    <position name="L_SHOULDER_R" joint="L_SHOULDER_R" class="arm"/>
    <position name="L_SHOULDER_Y" joint="L_SHOULDER_Y" class="arm"/>
    <position name="L_ELBOW_P" joint="L_ELBOW_P" class="arm"/>
    <position name="L_WRIST_Y" joint="L_WRIST_Y" class="wrist"/>
    <position name="L_WRIST_P" joint="L_WRIST_P" class="wrist"/>
    <position name="L_WRIST_R" joint="L_WRIST_R" class="wrist"/>
  </actuator>

  <sensor>
    <force name="RightFootForceSensor_force" site="RightFootForceSensor"/>
    <torque name="RightFootForceSensor_torque" site="RightFootForceSensor"/>
    <force name="LeftFootForceSensor_force" site="LeftFootForceSensor"/>
    <torque name="LeftFootForceSensor_torque" site="LeftFootForceSensor"/>
    <force name="RightHandForceSensor_force" site="RightHandForceSensor"/>
    <torque name="RightHandForceSensor_torque" site="RightHandForceSensor"/>
    <force name="LeftHandForceSensor_force" site="LeftHandForceSensor"/>
    <torque name="LeftHandForceSensor_torque" site="LeftHandForceSensor"/>
    <gyro name="imu_gyro" site="imu"/>
    <accelerometer name="imu_accel" site="imu"/>
    <framequat name="imu_quat" objtype="site" objname="imu"/>
  </sensor>

  <keyframe>
    <!-- half_sitting (pymanoid's posture made symmetric, deg): HIP_P -22, KNEE_P 41.25,
         ANKLE_P -19.25 (pymanoid: -18.75; changed so that the soles are flat:
         HIP_P + KNEE_P + ANKLE_P = 0), CHEST_P 8, SHOULDER_P -3, R/L_SHOULDER_R -10/+10,
         ELBOW_P -30, others 0. The base is placed so that the soles' midpoint is at the
         world origin, 0.04 mm into the floor (the contact's static penetration
         under the robot's weight, so that the start is not a drop). -->
    <key name="half_sitting"
         qpos="-0.036635 -0.000000 0.746968 1.000000 0.000000 0.000000 0.000000 0.000000 0.000000 -0.383972 0.719948 -0.335976 0.000000 0.000000 0.000000 -0.383972 0.719948 -0.335976 0.000000 0.139626 0.000000 0.000000 0.000000 -0.052360 -0.174533 0.000000 -0.523599 0.000000 0.000000 0.000000 -0.052360 0.174533 0.000000 -0.523599 0.000000 0.000000 0.000000"
         ctrl="0.000000 0.000000 -0.383972 0.719948 -0.335976 0.000000 0.000000 0.000000 -0.383972 0.719948 -0.335976 0.000000 0.139626 0.000000 0.000000 0.000000 -0.052360 -0.174533 0.000000 -0.523599 0.000000 0.000000 0.000000 -0.052360 0.174533 0.000000 -0.523599 0.000000 0.000000 0.000000"/>
  </keyframe>
</mujoco>
