# Tidy a table: three cubes into a bin. The bin stands 0.40 m high, its floor named ``bin``,
# with walls 0.15 m high around it; each cube goes where the robot chooses on the bin's floor,
# clear of the walls and of the cubes placed before it. SA checks all six steps before the
# base moves, each from where the steps before leave the robot and the cubes.
name: tidy
description: three cubes from a table into a bin
robot: ../configs/robuter_ulm.yaml
world:
  obstacles:
    - {type: polygon, vertices: [[2.600, -0.300], [3.200, -0.300], [3.200, 0.300], [2.600, 0.300]], height: 0.7, name: table}
    # the bin: its floor (0.40 m high) and four walls from 0.40 to 0.55 m, 2 cm thick
    - {type: polygon, vertices: [[2.600, 1.300], [3.000, 1.300], [3.000, 1.700], [2.600, 1.700]], height: 0.40, name: bin}
    - {type: polygon, vertices: [[2.600, 1.300], [3.000, 1.300], [3.000, 1.320], [2.600, 1.320]], z: [0.40, 0.55], name: bin wall}
    - {type: polygon, vertices: [[2.600, 1.680], [3.000, 1.680], [3.000, 1.700], [2.600, 1.700]], z: [0.40, 0.55], name: bin wall}
    - {type: polygon, vertices: [[2.600, 1.320], [2.620, 1.320], [2.620, 1.680], [2.600, 1.680]], z: [0.40, 0.55], name: bin wall}
    - {type: polygon, vertices: [[2.980, 1.320], [3.000, 1.320], [3.000, 1.680], [2.980, 1.680]], z: [0.40, 0.55], name: bin wall}
  objects:
    - {name: red, position: [2.75, -0.15, 0.72], size: [0.04, 0.04, 0.04], color: [220, 40, 40]}
    - {name: green, position: [2.75, 0.0, 0.72], size: [0.04, 0.04, 0.04], color: [40, 180, 60]}
    - {name: blue, position: [2.75, 0.15, 0.72], size: [0.04, 0.04, 0.04], color: [40, 90, 220]}
start:
  base: {x: 1.0, y: 0, theta: 0, angle_unit: deg}
  arm:
    pose:
      position: [51.63, -10.85, 66.5]
      length_unit: cm
      euler: {seq: ZXZ, deg: [-90, -90, -90]}
mission:
  type: sequence
  steps:
    - {type: pick_place, object: red, place: {on: bin}}
    - {type: pick_place, object: green, place: {on: bin}}
    - {type: pick_place, object: blue, place: {on: bin}}
speed: 5
timeout: 1200
