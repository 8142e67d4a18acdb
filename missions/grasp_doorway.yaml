# The cube on a table in a room whose only doorway is in a side wall, off the straight line
# from the start: the base must go round the room to the door, through it (1.0 m for a base
# 0.68 m wide) and to the New Position inside. The planner's case (docs/navigation.md).
name: grasp_doorway
description: grasp the cube in a room entered by a 1.0 m side door, off the straight line
robot: ../configs/robuter_ulm.yaml
world:
  obstacles:
    # the room: 4.4 m square, walls 0.15 m thick, centred on the table
    - {type: polygon, vertices: [[3.0, -1.2], [3.15, -1.2], [3.15, 3.2], [3.0, 3.2]]}   # facing the start
    - {type: polygon, vertices: [[7.25, -1.2], [7.4, -1.2], [7.4, 3.2], [7.25, 3.2]]}   # back
    - {type: polygon, vertices: [[3.0, 3.05], [7.4, 3.05], [7.4, 3.2], [3.0, 3.2]]}     # north
    # south, the door between x = 5.6 and 6.6
    - {type: polygon, vertices: [[3.0, -1.2], [5.6, -1.2], [5.6, -1.05], [3.0, -1.05]]}
    - {type: polygon, vertices: [[6.6, -1.2], [7.4, -1.2], [7.4, -1.05], [6.6, -1.05]]}
    # the table (0.4 m square, top 0.645 m high)
    - {type: polygon, vertices: [[5.0, 0.8], [5.4, 0.8], [5.4, 1.2], [5.0, 1.2]], height: 0.645, name: table}
  objects:
    - {name: cube, position: [5.2, 1.0, 0.6653], size: [0.04, 0.04, 0.04], color: [220, 40, 40]}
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
    position: [5.2, 1.0, 0.6653]
    euler: {seq: ZXZ, deg: [-152, -128, -76]}
speed: 5
timeout: 600
