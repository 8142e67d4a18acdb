# A U-shaped trap open toward the start, the table behind its bottom: the straight way leads
# into the U, where a base with only a local planner is stuck. The global planner goes round.
name: grasp_u_trap
description: grasp the cube on a table behind a U-shaped trap open toward the start
robot: ../configs/robuter_ulm.yaml
world:
  obstacles:
    # the U: its bottom at x = 3.0, its arms back to x = 1.2, 2.6 m apart
    - {type: polygon, vertices: [[2.85, -1.3], [3.0, -1.3], [3.0, 1.3], [2.85, 1.3]]}
    - {type: polygon, vertices: [[1.2, 1.15], [3.0, 1.15], [3.0, 1.3], [1.2, 1.3]]}
    - {type: polygon, vertices: [[1.2, -1.3], [3.0, -1.3], [3.0, -1.15], [1.2, -1.15]]}
    # the table (0.4 m square, top 0.645 m high)
    - {type: polygon, vertices: [[5.0, -0.2], [5.4, -0.2], [5.4, 0.2], [5.0, 0.2]], height: 0.645, name: table}
  objects:
    - {name: cube, position: [5.2, 0.0, 0.6653], size: [0.04, 0.04, 0.04], color: [220, 40, 40]}
start:
  base: {x: 0, y: 0, theta: 0, angle_unit: deg}
  arm:
    pose:   # the paper's initial arm pose in R_M
      position: [51.63, -10.85, 66.5]
      length_unit: cm
      euler: {seq: ZXZ, deg: [-90, -90, -90]}
mission:
  type: grasp
  object: cube
  target:   # the paper's grasp orientation
    position: [5.2, 0.0, 0.6653]
    euler: {seq: ZXZ, deg: [-152, -128, -76]}
speed: 5
timeout: 600
