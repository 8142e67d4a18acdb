# A box standing on the floor: a 5 x 5 x 100 cm post, grasped at its middle, 0.5 m up (the
# base's deck is 0.64 m high: the arm reaches down over its edge).
name: grasp_floor
description: grasp a tall box standing on the floor; the robot chooses the grasp
robot: ../configs/robuter_ulm.yaml
world:
  objects:
    - {name: post, position: [2.5, -0.5, 0.5], size: [0.05, 0.05, 1.0], color: [200, 80, 200]}
start:
  base: {x: 0, y: 0, theta: 0, angle_unit: deg}
  arm:
    pose:
      position: [51.63, -10.85, 66.5]
      length_unit: cm
      euler: {seq: ZXZ, deg: [-90, -90, -90]}
mission:
  type: grasp
  object: post
speed: 5
timeout: 600
