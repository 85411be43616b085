<!--
  The balance-sim world: the simulation options, a floor and a vertical wall
  (world geoms), a light. It holds no robot: a robot description attaches its
  robot to this world as body 1 (balance_sim/robot/robots/world.py), so every
  robot meets the same physics. balance_sim/sim/scene.py then places the wall
  (distance, friction) and sets the floor friction through mujoco.MjSpec.
-->
<mujoco model="balance_sim_world">
  <!-- timestep 2 ms: the soles' contact time constant (5 ms) must be at least
       twice the step, and the servos (HRP-4: kp 3000 on a 0.1 kg m^2 armature)
       stay well inside the explicit stability bound; 2 ms keeps a 10 s stand at
       several times real time. A 200 Hz controller ticks every 2.5 steps, so
       the runner uses 250 Hz (2 steps) or timestep 1 ms (5 steps).
       implicitfast: the actuators' kv and the joint damping are integrated
       implicitly. Newton + elliptic cone: the friction cone is solved
       exactly. impratio 100 makes friction much harder than the normal
       contact, so that the soles do not creep under a sustained tangential
       load: with a 35 N push held on the HRP-4's waist, the soles crept
       35 um/s at impratio 10, 12 um/s at 30 and 3.6 um/s at 100 (noslip
       iterations remove it fully but cost 23 % more time). The kinetic
       friction of a sliding pad stays the configured mu (0.3015 for mu 0.3 at
       10, 30 and 100). -->
  <option timestep="0.002" integrator="implicitfast" solver="Newton" iterations="50"
          tolerance="1e-10" cone="elliptic" impratio="100">
    <!-- A bad acceleration must show up in data.warning, not as a silent reset. -->
    <flag autoreset="disable"/>
  </option>

  <visual>
    <global offwidth="1280" offheight="720"/>
  </visual>

  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" directional="true"/>
    <!-- World geoms: contype 2 / conaffinity 1 meet only the robot's sole and
         palm geoms (contype 1 / conaffinity 2). Priority 1: their friction,
         solref and solimp set the contact parameters.
         Floor: friction 1.0 by default (scenario setting); solref 5 ms, stiffer
         than MuJoCo's default 20 ms, so that the soles hold under a push. -->
    <geom name="floor" type="plane" size="0 0 0.05" contype="2" conaffinity="1" priority="1"
          condim="3" friction="1.0 0.005 0.0001" solref="0.005 1" rgba="0.8 0.8 0.75 1"/>
    <!-- Wall: a vertical box whose face (normal -x) is 0.8 m ahead of the soles'
         midpoint by default; thickness 0.1 m, 2 m wide, 2 m high. -->
    <geom name="wall" type="box" size="0.05 1.0 1.0" pos="0.85 0 1.0" contype="2" conaffinity="1"
          priority="1" condim="3" friction="0.5 0.005 0.0001" solref="0.01 1"
          rgba="0.6 0.7 0.8 1"/>
  </worldbody>
</mujoco>
