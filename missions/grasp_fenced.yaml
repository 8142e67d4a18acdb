# A cube inside a low fence on a table: strips 10 cm high on three sides, 8 cm from the cube;
# the fourth side, toward the start, is open.
name: grasp_fenced
description: grasp a cube inside a low fence on a table; the robot chooses the grasp
robot: ../configs/robuter_ulm.yaml
world:
  obstacles:
    - {type: polygon, vertices: [[2.750, -0.250], [3.250, -0.250], [3.250, 0.250], [2.750, 0.250]], height: 0.645, name: table}
    - {type: polygon, vertices: [[3.100, -0.105], [3.110, -0.105], [3.110, 0.105], [3.100, 0.105]], z: [0.645, 0.745], name: back fence}
    - {type: polygon, vertices: [[2.895, 0.100], [3.105, 0.100], [3.105, 0.110], [2.895, 0.110]], z: [0.645, 0.745], name: left fence}
    - {type: polygon, vertices: [[2.895, -0.110], [3.105, -0.110], [3.105, -0.100], [2.895, -0.100]], z: [0.645, 0.745], name: right fence}
  objects:
    - {name: cube, position: [3.0, 0.0, 0.6653], size: [0.04, 0.04, 0.04], color: [220, 160, 40]}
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
