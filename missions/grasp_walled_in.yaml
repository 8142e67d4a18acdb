# The table walled in on all four sides: the arm could reach the cube from a base pose inside
# the walls, but no path leads there. SA refuses the mission before anything moves ("no path
# to any base pose that reaches the target"): `mobman launch` exits 3.
name: grasp_walled_in
description: a table walled in on all sides, refused as impossible before the base moves
robot: ../configs/robuter_ulm.yaml
world:
  obstacles:
    # walls 0.15 m thick round a 3.4 m square about the table: room inside for the base
    - {type: polygon, vertices: [[2.8, -2.7], [6.2, -2.7], [6.2, -2.55], [2.8, -2.55]]}
    - {type: polygon, vertices: [[2.8, 0.55], [6.2, 0.55], [6.2, 0.7], [2.8, 0.7]]}
    - {type: polygon, vertices: [[2.8, -2.7], [2.95, -2.7], [2.95, 0.7], [2.8, 0.7]]}
    - {type: polygon, vertices: [[6.05, -2.7], [6.2, -2.7], [6.2, 0.7], [6.05, 0.7]]}
    # the table (0.4 m square, top 0.645 m high)
    - {type: polygon, vertices: [[4.3, -1.2], [4.7, -1.2], [4.7, -0.8], [4.3, -0.8]], height: 0.645, name: table}
  objects:
    - {name: cube, position: [4.5, -1.0, 0.6653], size: [0.04, 0.04, 0.04], color: [220, 40, 40]}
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
    position: [4.5, -1.0, 0.6653]
    euler: {seq: ZXZ, deg: [-152, -128, -76]}
speed: 5
timeout: 600
