# A cube on a shelf's lower board: the table top 0.645 m, a board above it from 0.93 to
# 0.95 m (0.245 m above the cube's top), side panels at both ends. From above there is no
# room for the forearm: the robot chooses a grasp from the open front.
name: grasp_shelf
description: grasp a cube under a shelf board; the robot chooses the grasp
robot: ../configs/robuter_ulm.yaml
world:
  obstacles:
    - {type: polygon, vertices: [[2.600, -1.200], [3.400, -1.200], [3.400, -0.800], [2.600, -0.800]], height: 0.645, name: shelf}
    - {type: polygon, vertices: [[2.600, -1.200], [3.400, -1.200], [3.400, -0.800], [2.600, -0.800]], z: [0.93, 0.95], name: board}
    - {type: polygon, vertices: [[2.580, -1.200], [2.600, -1.200], [2.600, -0.800], [2.580, -0.800]], height: 0.95, name: left panel}
    - {type: polygon, vertices: [[3.400, -1.200], [3.420, -1.200], [3.420, -0.800], [3.400, -0.800]], height: 0.95, name: right panel}
  objects:
    - {name: cube, position: [3.0, -1.0, 0.6653], size: [0.04, 0.04, 0.04], color: [40, 160, 220]}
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
