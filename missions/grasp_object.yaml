# The paper's grasp mission (Hentout et al., Section V.B and Figs. 6-9), in metres.
# The object lies far outside the arm's workspace, behind obstacles: HARA asks HMRA for a New
# Position, LMRA drives there around the obstacles, the camera corrects the target, the arm
# grasps. How the paper's numbers were read is in docs/missions.md.
name: grasp_object
description: grasp the cube on the table 6.5 m away, behind obstacles (paper V.B)
robot: ../configs/robuter_ulm.yaml
world:
  obstacles:
    # Fig. 8: obstacles between the start and the New Position (the paper prints no
    # coordinates; these leave one free way around).
    - {type: polygon, vertices: [[-1.9, -0.2], [-1.3, -0.2], [-1.3, 0.9], [-1.9, 0.9]]}
    - {type: circle, center: [-2.4, -2.0], radius: 0.35}
    - {type: polygon, vertices: [[-3.9, -1.2], [-3.3, -1.2], [-3.3, -0.5], [-3.9, -0.5]]}
    # the table the cube stands on (0.4 m square, top 0.645 m high)
    - {type: polygon, vertices: [[-5.37, -4.125], [-4.97, -4.125], [-4.97, -3.725], [-5.37, -3.725]], height: 0.645, name: table}
  objects:
    # (-517, -392.5) cm of the paper's Target, at the Target's height: z = 25.30 mm in R_M,
    # 12 + 52 + 2.53 cm above the floor.
    - {name: cube, position: [-5.17, -3.925, 0.6653], size: [0.04, 0.04, 0.04], color: [220, 40, 40]}
start:
  base: {x: 0, y: 0, theta: 0, angle_unit: deg}
  arm:
    # the paper's initial arm pose in R_M: (51.63, -10.85, 66.5 cm; -90, -90, -90 deg), ZXZ
    pose:
      position: [51.63, -10.85, 66.5]
      length_unit: cm
      euler: {seq: ZXZ, deg: [-90, -90, -90]}
mission:
  type: grasp
  object: cube
  # the paper's Target: the cube's centre, the gripper at (-152, -128, -76) deg, ZXZ
  target:
    position: [-5.17, -3.925, 0.6653]
    euler: {seq: ZXZ, deg: [-152, -128, -76]}
speed: 5
timeout: 600
