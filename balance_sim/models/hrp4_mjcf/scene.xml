<!--
  The balance-sim scene of the HRP-4-class robot: the robot (hrp4.xml) in the
  world every robot shares (../world.xml: the physics options, floor, wall and
  light, each value explained there). The robot comes first, so it is body 1.
  balance_sim/sim/scene.py rebuilds this scene with mujoco.MjSpec to place the
  wall (distance, friction) and set the floor friction without editing files.
-->
<mujoco model="hrp4_scene">
  <include file="hrp4.xml"/>
  <include file="../world.xml"/>
</mujoco>
