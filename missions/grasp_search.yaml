# The cube is not where the mission says: the target is a guess 6 cm off, and only the camera
# finds the real position (search: true). HARA moves the base for the guess, looks from the
# pre-grasp pose, and grasps where the VSA saw the cube.
name: grasp_search
description: the camera must find a cube 6 cm from where the mission guesses it
robot: ../configs/robuter_ulm.yaml
world:
  obstacles:
    - {type: polygon, vertices: [[1.55, 0.55], [1.95, 0.55], [1.95, 0.95], [1.55, 0.95]], height: 0.645, name: table}
  objects:
    - {name: cube, position: [1.79, 0.70, 0.6653], size: [0.04, 0.04, 0.04], color: [60, 200, 60]}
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
  search: true
  target:
    position: [1.75, 0.75, 0.6653]   # the guess: the cube is really at (1.79, 0.70)
    euler: {seq: ZXZ, deg: [-152, -128, -76]}
speed: 5
timeout: 300
