# Pick and place: the paper's cube (grasp_object's world, Hentout et al. Section V.B) carried
# from its table to a second, lower table. SA checks both steps before anything moves: the
# grasp (as in the paper's mission, the robot's choice), then where on table_b the cube can
# stand (clear of the edges, reachable from a base pose with a path), with the arm folded in
# between and the cube held while the base drives.
name: pick_place
description: carry the paper's cube from its table to a lower table 2.2 m away
robot: ../configs/robuter_ulm.yaml
world:
  obstacles:
    - {type: polygon, vertices: [[-1.9, -0.2], [-1.3, -0.2], [-1.3, 0.9], [-1.9, 0.9]]}
    - {type: circle, center: [-2.4, -2.0], radius: 0.35}
    - {type: polygon, vertices: [[-3.9, -1.2], [-3.3, -1.2], [-3.3, -0.5], [-3.9, -0.5]]}
    - {type: polygon, vertices: [[-5.37, -4.125], [-4.97, -4.125], [-4.97, -3.725], [-5.37, -3.725]], height: 0.645, name: table}
    # not in the paper: a lower table to put the cube on
    - {type: polygon, vertices: [[-3.0, -4.5], [-2.5, -4.5], [-2.5, -4.0], [-3.0, -4.0]], height: 0.45, name: table_b}
  objects:
    - {name: cube, position: [-5.17, -3.925, 0.6653], size: [0.04, 0.04, 0.04], color: [220, 40, 40]}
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
  place: {on: table_b}
speed: 5
timeout: 900
