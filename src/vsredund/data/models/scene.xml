<!--
  The shared environment of a robot folder that has no scene.xml of its own (robots as data: a robot.toml
  without a `scene` key): floor, lights, the target board and an outside camera. The robot itself is not
  in this file: vsredund.sim.mujoco.scene compiles example-robot-data's URDF with MjSpec, attaches it at the
  world origin, and adds the wrist camera on the flange from the robot's robot.toml (one source of truth
  for MuJoCo and Pinocchio).

  Target board ("target", a mocap body, so its pose is set at run time without physics): a white plate
  with a black square in the board's x-y plane, centred on the body origin, normal along the body z. The
  square protrudes 0.25 mm on BOTH faces of the plate so the board reads the same from either side; the
  sizes below are placeholders that MujocoArm.set_target overwrites (square side, plate = 3 × side).
  Contacts are on (vsredund.sim.mujoco.scene): the board and the floor are obstacles to the arm.
-->
<mujoco model="default_scene">
  <compiler angle="radian"/>
  <option timestep="0.001" integrator="implicitfast"/>

  <visual>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.4 0.4 0.4" specular="0 0 0"/>
    <quality shadowsize="0" offsamples="0"/>
    <global offwidth="1280" offheight="960"/>
    <map znear="0.01"/>
  </visual>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.6 0.7 0.8" rgb2="0.3 0.35 0.4" width="64" height="64"/>
    <material name="floor" rgba="0.55 0.56 0.58 1" specular="0" reflectance="0"/>
    <material name="board_white" rgba="1 1 1 1" specular="0" shininess="0" reflectance="0"/>
    <material name="board_black" rgba="0 0 0 1" specular="0" shininess="0" reflectance="0"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0.5 -0.5 3" dir="-0.1 0.1 -1" directional="true" diffuse="0.6 0.6 0.6" castshadow="true"/>
    <geom name="floor" type="plane" size="3 3 0.05" material="floor"/>
    <camera name="outside" pos="1.6 -1.2 1.0" xyaxes="0.693 0.721 0 -0.277 0.266 0.923" fovy="45"/>
    <body name="target" mocap="true" pos="0.45 0 0.001">
      <geom name="target_plate" type="box" size="0.3 0.3 0.00025" material="board_white"/>
      <geom name="target_square" type="box" size="0.1 0.1 0.0005" material="board_black"/>
    </body>
  </worldbody>
</mujoco>
