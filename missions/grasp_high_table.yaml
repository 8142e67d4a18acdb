# A cube on a table higher than the paper's (top 0.85 m), 3 m away: no orientation is given,
# so the robot chooses the grasp (docs/arm.md); it drives beside the table and grasps.
name: grasp_high_table
description: grasp a cube on a 0.85 m table; the robot chooses the grasp
robot: ../configs/robuter_ulm.yaml
world:
  obstacles:
    - {type: polygon, vertices: [[2.800, 0.800], [3.200, 0.800], [3.200, 1.200], [2.800, 1.200]], height: 0.85, name: table}
  objects:
    - {name: cube, position: [3.0, 1.0, 0.87], size: [0.04, 0.04, 0.04], color: [220, 40, 40]}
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
