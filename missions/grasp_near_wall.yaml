# A cube 8 cm from a wall, on a table pushed against it: the gripper must not touch the wall.
name: grasp_near_wall
description: grasp a cube on a table against a wall; the robot chooses the grasp
robot: ../configs/robuter_ulm.yaml
world:
  obstacles:
    - {type: polygon, vertices: [[2.0, 1.4], [5.0, 1.4], [5.0, 1.55], [2.0, 1.55]], name: wall}
    - {type: polygon, vertices: [[3.200, 1.000], [3.800, 1.000], [3.800, 1.400], [3.200, 1.400]], height: 0.645, name: table}
  objects:
    - {name: cube, position: [3.5, 1.32, 0.6653], size: [0.04, 0.04, 0.04], color: [60, 200, 60]}
start:
  base: {x: 0, y: 0, theta: 0, angle_unit: deg}
  arm:
    pose:
      position: [51.63, -10.85, 66.5]
      length_unit: cm
      euler: {seq: ZXZ, deg: [-90, -90, -90]}
mission:
  type: grasp
  object: cube
speed: 5
timeout: 600
