# A small swarm that exercises the runtime: `mobman swarm configs/swarms/demo.yaml`.
robot: demo
profile: local
clock: wall
agents:
  - {name: alice, kind: echo}
  - {name: bob, kind: echo}
  - {name: carol, kind: idle}
