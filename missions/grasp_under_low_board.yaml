# Impossible: a board 5 mm above the cube's top leaves no room for the gripper from any side.
# SA refuses before anything moves (exit 3) and names the board.
name: grasp_under_low_board
description: a cube under a board too low for the gripper
robot: ../configs/robuter_ulm.yaml
world:
  obstacles:
    - {type: polygon, vertices: [[2.700, -0.300], [3.300, -0.300], [3.300, 0.300], [2.700, 0.300]], height: 0.645, name: table}
    - {type: polygon, vertices: [[2.700, -0.300], [3.300, -0.300], [3.300, 0.300], [2.700, 0.300]], z: [0.69, 0.71], name: board}
  objects:
    - {name: cube, position: [3.0, 0.0, 0.6653], size: [0.04, 0.04, 0.04]}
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
timeout: 300
