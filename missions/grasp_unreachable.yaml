# A cube on a shelf 2.5 m above the floor, out of the arm's vertical reach from any base
# pose: SA refuses before anything moves ("Mission impossible").
name: grasp_unreachable
description: a cube on a high shelf, out of reach from anywhere
robot: ../configs/robuter_ulm.yaml
world:
  obstacles:
    # the shelf: a 0.3 m square pillar whose top is 2.48 m above the floor
    - {type: polygon, vertices: [[1.85, 0.85], [2.15, 0.85], [2.15, 1.15], [1.85, 1.15]], height: 2.48, name: shelf}
  objects:
    - {name: cube, position: [2.0, 1.0, 2.5], size: [0.04, 0.04, 0.04]}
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
    position: [2.0, 1.0, 2.5]
    euler: {seq: ZXZ, deg: [-152, -128, -76]}
speed: 5
timeout: 300
