# A cube within the arm's reach from the start: no base motion, the arm grasps at once.
# The cube is where the paper's grasp configuration Q = (-53, 9, 30, 30, 14, -10) deg puts the
# tool point from the base at the origin (FK: 40.01, -71.57, 66.53 cm), with the paper's
# Target orientation: IK finds Q again to within 1.2 deg per joint.
name: grasp_near
description: grasp a cube in front of the robot without moving the base
robot: ../configs/robuter_ulm.yaml
world:
  obstacles:
    # the table the cube stands on: 0.3 m square, top 0.645 m high, 0.23 m from the base's side
    - {type: polygon, vertices: [[0.25, -0.5657], [0.55, -0.5657], [0.55, -0.8657], [0.25, -0.8657]], height: 0.645, name: table}
  objects:
    - {name: cube, position: [0.4001, -0.7157, 0.6653], size: [0.04, 0.04, 0.04], color: [40, 160, 220]}
start:
  base: {x: 0, y: 0, theta: 0}
  arm:
    pose:
      position: [51.63, -10.85, 66.5]
      length_unit: cm
      euler: {seq: ZXZ, deg: [-90, -90, -90]}
mission:
  type: grasp
  object: cube
  target:
    position: [0.4001, -0.7157, 0.6653]
    euler: {seq: ZXZ, deg: [-152, -128, -76]}
speed: 5
timeout: 300
