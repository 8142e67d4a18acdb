# A cube on a shelf 2.5 m above the floor, out of the arm's vertical reach from any base
# pose: SA refuses before anything moves ("Mission impossible").
name: grasp_unreachable
description: a cube on a high shelf, out of reach from anywhere
robot: ../configs/robuter_ulm.yaml
world:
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
