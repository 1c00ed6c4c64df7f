<!--
  pliant mobile manipulator: an omnidirectional base with a torso and one human-scale,
  torque-controlled 7-DoF right arm carrying a six-axis force/torque sensor and a two-finger
  gripper. A simulation stand-in for the platform of Lutscher et al., ICRA 2010, Sec. III-A.

  Frames. World z is up; the robot stands at the origin facing +x. Every body frame is aligned
  with the world at q = 0, where the arm points straight forward (+x) at shoulder height.

  Joints (q = (x, y, yaw, lift, q_arm), docs/conventions.md):
    base_x, base_y  slides along world x and y, unbounded      velocity-command servos, 0.5 m/s
    base_yaw        hinge about world z, unbounded             velocity-command servo, 1.0 rad/s
    torso_lift      slide along z: lowers or raises the torso  [-0.55, 0.25] m   600 N
                    and the arm (shoulder 0.50-1.30 m high), as the lifts of PR2, TIAGo, Fetch
                    (a longer stroke, as Stretch's: an oven door's handle ends 0.2 m up)
    arm_1  shoulder pitch   +: raises the arm                  [-1.7, 1.6] rad   80 N m
    arm_2  shoulder yaw     +: swings the arm inwards (+y)     [-1.4, 1.0] rad   80 N m
    arm_3  upper-arm roll   about the upper arm                [-2.0, 2.0] rad   60 N m
    arm_4  elbow            +: flexes (0 = straight arm)       [ 0.0, 2.4] rad   50 N m
    arm_5  forearm roll     about the forearm                  [-2.4, 2.4] rad   15 N m
    arm_6  wrist yaw        +: turns the hand to +y            [-2.0, 2.0] rad   15 N m
    arm_7  wrist pitch      +: raises the hand                 [-2.0, 2.0] rad   15 N m
  The axes of arm_1..arm_3 meet at the shoulder centre, those of arm_5..arm_7 at the wrist
  centre (spherical wrist). Upper arm and forearm are 0.30 m long.

  Hand. The F/T sensor sits between link7 and the body `gripper`, whose origin is the mounting
  flange (0.06 m beyond the wrist centre). Site `ft_sensor` is at the flange and site `grasp`
  0.13 m further, between the fingertips. Both share the gripper frame: x = approach direction
  (wrist -> fingertips), y = direction along which the fingers close, z = axis of a grasped bar.
  The fingers are fixed (3.4 cm gap); a grasp is modelled by a weld to the grasp site.

  F/T sensor. `ft_force` / `ft_torque` report the wrench that link7 (the arm side) exerts on
  the gripper, in `ft_sensor` coordinates, moment about the `ft_sensor` origin. At rest it
  balances the gripper: reading = -(gripper gravity + external wrench on the gripper).
  (Measured in tests/sim/test_robot.py.) This is the negative of the raw-reading convention of
  docs/conventions.md (tool on sensor).

  Collisions. Collision geoms (class `collision`, group 3) keep MuJoCo's default
  contype = conaffinity = 1, so they touch the furniture, the floor, the base/torso and every
  non-adjacent link. MuJoCo never tests a body against its parent, and the torso slides over the
  column of the base (its parent), which covers all pairs that overlap by construction; the remaining shoulder and
  wrist geoms are spheres centred on the joint centres, clear of the next-but-one link, so no
  <exclude> is needed. Visual geoms (class `visual`, group 2) never collide. The chassis floats
  3 cm above the floor (the wheels are visual only); the base is driven through its joints.

  Inertias are those of the solid primitives that make up each link, rounded.
-->
<mujoco model="pliant_robot">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="robot">
      <geom material="link"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2"/>
      </default>
      <default class="collision">
        <geom group="3" material="collision"/>
      </default>
      <!-- Footprint points of the chassis and torso outline (corners and edge middles; no
           contact, no mass, hidden in group 5). The base's proximity sensing measures the
           furniture from each of them as well as from the outline boxes: a box face parallel
           to a panel then gives the damper a row at each end, not one at a corner that jumps
           from end to end as the base turns. -->
      <default class="probe">
        <geom type="sphere" size="0.005" contype="0" conaffinity="0" group="5" mass="0"/>
      </default>

      <!-- Base: drives that take a velocity command and hold it under load, like the wheel
           servos of an omnidirectional platform (PI on wheel speed): an `intvelocity`
           actuator integrates the command into a reference pose (its activation) and servos
           the joint onto it, force = kp (∫u dt − q) − kv q̇. A plain velocity servo
           (force = kv (u − q̇)) slips under a steady load: the 40 N an arm pushes a latch
           with at 0.8 m from the base centre turned the base back at 0.03 rad/s and capped the
           force the hand could build. Here 50 N moves the base 1 mm, 30 N m turns it
           1.5 mrad; the damping stands for rolling resistance. The world sets the
           activations to the base pose whenever it places the robot. -->
      <default class="base_slide">
        <joint type="slide" damping="20"/>
        <intvelocity kp="50000" kv="5000" actrange="-1000 1000" ctrlrange="-0.5 0.5"
                     forcerange="-600 600"/>
      </default>
      <default class="base_hinge">
        <joint type="hinge" damping="5"/>
        <intvelocity kp="20000" kv="1000" actrange="-1000 1000" ctrlrange="-1 1"
                     forcerange="-300 300"/>
      </default>

      <!-- Torso lift: a ball-screw column; armature = reflected inertia of the screw [kg]. -->
      <default class="lift">
        <joint type="slide" damping="100" armature="5"/>
        <motor ctrlrange="-600 600"/>
      </default>

      <!-- Arm: harmonic-drive-like joints; armature = reflected rotor inertia [kg m^2]. -->
      <default class="shoulder">
        <joint damping="2" armature="0.3"/>
        <motor ctrlrange="-80 80"/>
      </default>
      <default class="upper_arm_roll">
        <joint damping="1.5" armature="0.2"/>
        <motor ctrlrange="-60 60"/>
      </default>
      <default class="elbow">
        <joint damping="1" armature="0.15"/>
        <motor ctrlrange="-50 50"/>
      </default>
      <default class="wrist">
        <joint damping="0.2" armature="0.03"/>
        <motor ctrlrange="-15 15"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="chassis" rgba="0.25 0.27 0.3 1"/>
    <material name="torso" rgba="0.75 0.77 0.8 1"/>
    <material name="link" rgba="0.92 0.92 0.9 1"/>
    <material name="drive" rgba="0.35 0.38 0.42 1"/>
    <material name="sensor" rgba="0.7 0.7 0.72 1"/>
    <material name="rubber" rgba="0.1 0.1 0.1 1"/>
    <material name="collision" rgba="0.9 0.4 0.3 0.4"/>
  </asset>

  <worldbody>
    <body name="base" childclass="robot">
      <joint name="base_x" class="base_slide" axis="1 0 0"/>
      <joint name="base_y" class="base_slide" axis="0 1 0"/>
      <joint name="base_yaw" class="base_hinge" axis="0 0 1"/>
      <!-- Chassis 0.50 x 0.44 x 0.32 m (0.51 m wide over the wheels), top 0.35 m, from 0.30 m
           behind the base centre to 0.20 m ahead of it: the shoulder (0.18 m ahead) stands at
           its front edge, so the arm reaches down in front of the chassis (an oven door's
           handle 0.33 m above the floor at the end of its arc, a chest's lid over its plinth)
           instead of over it (issue 10; the front was at 0.30 m before). -->
      <inertial pos="-0.05 0 0.19" mass="60" diaginertia="1.48 1.76 2.22"/>
      <geom name="chassis" class="collision" type="box" size="0.25 0.22 0.16" pos="-0.05 0 0.19"/>
      <geom name="probe_base_0" class="probe" pos="0.2 0.22 0.19"/>
      <geom name="probe_base_1" class="probe" pos="0.2 0 0.19"/>
      <geom name="probe_base_2" class="probe" pos="0.2 -0.22 0.19"/>
      <geom name="probe_base_3" class="probe" pos="-0.05 0.22 0.19"/>
      <geom name="probe_base_4" class="probe" pos="-0.05 -0.22 0.19"/>
      <geom name="probe_base_5" class="probe" pos="-0.3 0.22 0.19"/>
      <geom name="probe_base_6" class="probe" pos="-0.3 0 0.19"/>
      <geom name="probe_base_7" class="probe" pos="-0.3 -0.22 0.19"/>
      <geom class="visual" type="box" size="0.25 0.22 0.16" pos="-0.05 0 0.19" material="chassis"/>
      <geom class="visual" type="cylinder" size="0.05" fromto="0.13 0.225 0.05 0.13 0.255 0.05"
        material="rubber"/>
      <geom class="visual" type="cylinder" size="0.05"
        fromto="0.13 -0.225 0.05 0.13 -0.255 0.05" material="rubber"/>
      <geom class="visual" type="cylinder" size="0.05" fromto="-0.2 0.225 0.05 -0.2 0.255 0.05"
        material="rubber"/>
      <geom class="visual" type="cylinder" size="0.05"
        fromto="-0.2 -0.225 0.05 -0.2 -0.255 0.05" material="rubber"/>

      <!-- Lift column 0.18 x 0.30 m, fixed on the chassis, from its top to 0.65 m: below the
           torso's top at every lift, bare below the torso when the torso is raised (the torso's
           inner stage, visual only, fills the gap above it). -->
      <geom name="column" class="collision" type="box" size="0.09 0.15 0.15" pos="-0.01 0 0.50"/>
      <geom class="visual" type="box" size="0.09 0.15 0.15" pos="-0.01 0 0.50"
        material="drive"/>

      <!-- Torso 0.22 x 0.34 m from 0.58 m up to 1.20 m (at lift 0), sliding over the column
           (it sinks into the chassis at the lowest lift: a body never meets its parent);
           front face at x = 0.10 m. -->
      <body name="torso">
        <joint name="torso_lift" class="lift" axis="0 0 1" range="-0.55 0.25"/>
        <inertial pos="-0.01 0 0.85" mass="12" diaginertia="0.55 0.49 0.16"/>
        <geom name="torso" class="collision" type="box" size="0.11 0.17 0.31" pos="-0.01 0 0.89"/>
        <geom name="probe_torso_0" class="probe" pos="0.10 0.17 0.65"/>
        <geom name="probe_torso_1" class="probe" pos="0.10 0.0 0.65"/>
        <geom name="probe_torso_2" class="probe" pos="0.10 -0.17 0.65"/>
        <geom name="probe_torso_3" class="probe" pos="0.10 0.17 1.0"/>
        <geom name="probe_torso_4" class="probe" pos="0.10 0.0 1.0"/>
        <geom name="probe_torso_5" class="probe" pos="0.10 -0.17 1.0"/>
        <geom class="visual" type="box" size="0.11 0.17 0.31" pos="-0.01 0 0.89"
          material="torso"/>
        <!-- Inner stage of the column, below the torso (visual): 0.33-0.58 m at lift 0. -->
        <geom class="visual" type="box" size="0.08 0.14 0.125" pos="-0.01 0 0.455"
          material="drive"/>
        <!-- Bracket carrying the right shoulder in front of the torso. -->
        <geom class="visual" type="box" size="0.02 0.04 0.04" pos="0.12 -0.12 1.05"
          material="torso"/>

        <!-- Shoulder centre: 0.18 m ahead of the base centre, 0.12 m to the right, 1.05 m up. -->
        <body name="link1" pos="0.18 -0.12 1.05">
          <joint name="arm_1" class="shoulder" axis="0 -1 0" range="-1.7 1.6"/>
          <inertial pos="0 0 0" mass="1.2" diaginertia="0.0019 0.0018 0.0019"/>
          <geom name="shoulder" class="collision" type="sphere" size="0.06"/>
          <geom class="visual" type="cylinder" size="0.055" fromto="0 -0.05 0 0 0.05 0"
            material="drive"/>

          <body name="link2">
            <joint name="arm_2" class="shoulder" axis="0 0 1" range="-1.4 1.0"/>
            <inertial pos="0.03 0 0" mass="1" diaginertia="0.001 0.001 0.001"/>
            <geom class="visual" type="cylinder" size="0.045" fromto="0.03 0 -0.045 0.03 0 0.045"
              material="drive"/>

            <body name="link3">
              <joint name="arm_3" class="upper_arm_roll" axis="1 0 0" range="-2 2"/>
              <inertial pos="0.15 0 0" mass="2" diaginertia="0.0016 0.0158 0.0158"/>
              <geom name="upper_arm" class="collision" type="capsule" size="0.04"
                fromto="0.11 0 0 0.19 0 0"/>
              <geom class="visual" type="capsule" size="0.04" fromto="0.06 0 0 0.25 0 0"/>

              <!-- Elbow centre, 0.30 m from the shoulder centre. -->
              <body name="link4" pos="0.3 0 0">
                <joint name="arm_4" class="elbow" axis="0 -1 0" range="0 2.4"/>
                <inertial pos="0 0 0" mass="0.6" diaginertia="0.0008 0.0008 0.0008"/>
                <geom name="elbow" class="collision" type="sphere" size="0.05"/>
                <geom class="visual" type="cylinder" size="0.05" fromto="0 -0.045 0 0 0.045 0"
                  material="drive"/>

                <body name="link5">
                  <joint name="arm_5" class="wrist" axis="1 0 0" range="-2.4 2.4"/>
                  <inertial pos="0.14 0 0" mass="1.5" diaginertia="0.0009 0.0103 0.0103"/>
                  <geom name="forearm" class="collision" type="capsule" size="0.035"
                    fromto="0.11 0 0 0.21 0 0"/>
                  <geom class="visual" type="capsule" size="0.035" fromto="0.05 0 0 0.26 0 0"/>

                  <!-- Wrist centre, 0.30 m from the elbow centre. -->
                  <body name="link6" pos="0.3 0 0">
                    <joint name="arm_6" class="wrist" axis="0 0 1" range="-2.0 2.0"/>
                    <inertial pos="0 0 0" mass="0.35" diaginertia="0.0003 0.0003 0.0003"/>
                    <geom name="wrist" class="collision" type="sphere" size="0.045"/>
                    <geom class="visual" type="sphere" size="0.045" material="drive"/>

                    <body name="link7">
                      <joint name="arm_7" class="wrist" axis="0 -1 0" range="-2.0 2.0"/>
                      <inertial pos="0.04 0 0" mass="0.2" diaginertia="0.0001 0.0001 0.0001"/>
                      <geom class="visual" type="cylinder" size="0.035" fromto="0.03 0 0 0.06 0 0"
                        material="drive"/>

                      <!-- Mounting flange: the F/T sensor measures across this weld. -->
                      <body name="gripper" pos="0.06 0 0">
                        <inertial pos="0.058 0 0" mass="0.8" diaginertia="0.0007 0.0017 0.0019"/>
                        <site name="ft_sensor" size="0.01" rgba="1 0.5 0 1" group="4"/>
                        <site name="grasp" pos="0.13 0 0" size="0.01" rgba="0 0.8 0 1" group="4"/>
                        <geom name="ft_body" class="collision" type="cylinder" size="0.04"
                          fromto="0 0 0 0.025 0 0"/>
                        <geom class="visual" type="cylinder" size="0.04" fromto="0 0 0 0.025 0 0"
                          material="sensor"/>
                        <geom name="palm" class="collision" type="box" size="0.03 0.045 0.03"
                          pos="0.055 0 0"/>
                        <geom class="visual" type="box" size="0.03 0.045 0.03" pos="0.055 0 0"
                          material="drive"/>
                        <geom name="finger_left" class="collision" type="box"
                          size="0.035 0.007 0.012" pos="0.12 0.024 0"/>
                        <geom class="visual" type="box" size="0.035 0.007 0.012"
                          pos="0.12 0.024 0" material="rubber"/>
                        <geom name="finger_right" class="collision" type="box"
                          size="0.035 0.007 0.012" pos="0.12 -0.024 0"/>
                        <geom class="visual" type="box" size="0.035 0.007 0.012"
                          pos="0.12 -0.024 0" material="rubber"/>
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
    <intvelocity name="base_x_vel" class="base_slide" joint="base_x"/>
    <intvelocity name="base_y_vel" class="base_slide" joint="base_y"/>
    <intvelocity name="base_yaw_vel" class="base_hinge" joint="base_yaw"/>
    <motor name="torso_lift_motor" class="lift" joint="torso_lift"/>
    <motor name="arm_1_motor" class="shoulder" joint="arm_1"/>
    <motor name="arm_2_motor" class="shoulder" joint="arm_2"/>
    <motor name="arm_3_motor" class="upper_arm_roll" joint="arm_3"/>
    <motor name="arm_4_motor" class="elbow" joint="arm_4"/>
    <motor name="arm_5_motor" class="wrist" joint="arm_5"/>
    <motor name="arm_6_motor" class="wrist" joint="arm_6"/>
    <motor name="arm_7_motor" class="wrist" joint="arm_7"/>
  </actuator>

  <sensor>
    <force name="ft_force" site="ft_sensor"/>
    <torque name="ft_torque" site="ft_sensor"/>
  </sensor>
</mujoco>
