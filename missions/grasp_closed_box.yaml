# Impossible: the cube is inside a closed box on the table (four walls and a lid).
name: grasp_closed_box
description: a cube inside a closed box
robot: ../configs/robuter_ulm.yaml
world:
  obstacles:
    - {type: polygon, vertices: [[2.750, -0.250], [3.250, -0.250], [3.250, 0.250], [2.750, 0.250]], height: 0.645, name: table}
    - {type: polygon, vertices: [[3.080, -0.090], [3.090, -0.090], [3.090, 0.090], [3.080, 0.090]], z: [0.645, 0.745], name: box wall}
    - {type: polygon, vertices: [[2.910, -0.090], [2.920, -0.090], [2.920, 0.090], [2.910, 0.090]], z: [0.645, 0.745], name: box wall}
    - {type: polygon, vertices: [[2.910, 0.080], [3.090, 0.080], [3.090, 0.090], [2.910, 0.090]], z: [0.645, 0.745], name: box wall}
    - {type: polygon, vertices: [[2.910, -0.090], [3.090, -0.090], [3.090, -0.080], [2.910, -0.080]], z: [0.645, 0.745], name: box wall}
    - {type: polygon, vertices: [[2.910, -0.090], [3.090, -0.090], [3.090, 0.090], [2.910, 0.090]], z: [0.745, 0.755], name: box lid}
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
  type: grasp
  object: cube
speed: 5
timeout: 300
