# Impossible: the cube is to go on a table under a board 5 mm higher than the cube is tall. SA
# checks both steps before anything moves: the pick passes, but no place on the low table keeps
# 2 cm from the board, so it refuses the task (exit 3), naming step 2 and the board.
name: place_under_low_board
description: put a cube on a table under a board too low for it
robot: ../configs/robuter_ulm.yaml
world:
  obstacles:
    - {type: polygon, vertices: [[2.700, -0.300], [3.300, -0.300], [3.300, 0.300], [2.700, 0.300]], height: 0.645, name: table}
    - {type: polygon, vertices: [[2.700, 1.200], [3.300, 1.200], [3.300, 1.800], [2.700, 1.800]], height: 0.5, name: low_table}
    - {type: polygon, vertices: [[2.700, 1.200], [3.300, 1.200], [3.300, 1.800], [2.700, 1.800]], z: [0.545, 0.565], name: board}
  objects:
    - {name: cube, position: [3.0, 0.0, 0.6653], size: [0.04, 0.04, 0.04]}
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
  place: {on: low_table}
speed: 5
timeout: 300
