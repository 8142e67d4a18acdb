# The RobuTER/ULM's low level on the virtual robot: `mobman swarm configs/swarms/robuter.yaml`,
# then talk to lmra and lara (MoveTo, MoveArm, OpenGripper, ...) from another process.
robot: robuter
clock: sim
agents:
  - name: sim
    kind: sim
    settings:
      robot_config: configs/robuter_ulm.yaml
      speed: 1
      world:
        obstacles:
          - {type: circle, center: [2.0, 0.1], radius: 0.35}
          - {type: polygon, vertices: [[3.2, -1.6], [3.8, -1.6], [3.8, -0.4], [3.2, -0.4]]}
        objects:
          - {name: cube, position: [6.6, 0.0, 0.7], size: [0.04, 0.04, 0.04], color: [220, 40, 40]}
  - name: lmra
    kind: lmra
    settings: {robot_config: configs/robuter_ulm.yaml}
  - name: lara
    kind: lara
    settings: {robot_config: configs/robuter_ulm.yaml}
