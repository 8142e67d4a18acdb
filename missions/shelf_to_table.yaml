# From a shelf to a table: the cube on the shelf's lower board (grasp_shelf's world), under a
# board 0.245 m above its top, is grasped from the open front and carried to a table 1.6 m
# away, 0.5 m high, where the robot chooses the place.
name: shelf_to_table
description: carry a cube from under a shelf board to a table
robot: ../configs/robuter_ulm.yaml
world:
  obstacles:
    - {type: polygon, vertices: [[2.600, -1.200], [3.400, -1.200], [3.400, -0.800], [2.600, -0.800]], height: 0.645, name: shelf}
    - {type: polygon, vertices: [[2.600, -1.200], [3.400, -1.200], [3.400, -0.800], [2.600, -0.800]], z: [0.93, 0.95], name: board}
    - {type: polygon, vertices: [[2.580, -1.200], [2.600, -1.200], [2.600, -0.800], [2.580, -0.800]], height: 0.95, name: left panel}
    - {type: polygon, vertices: [[3.400, -1.200], [3.420, -1.200], [3.420, -0.800], [3.400, -0.800]], height: 0.95, name: right panel}
    - {type: polygon, vertices: [[2.750, 0.600], [3.250, 0.600], [3.250, 1.100], [2.750, 1.100]], height: 0.5, name: table}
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
  type: pick_place
  object: cube
  place: {on: table}
speed: 5
timeout: 900
