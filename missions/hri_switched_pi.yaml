# Collaborative mode, switched PI (eq. 9, Fig. 9): released, the handle is back within e_tol,
# the integral leaks at Ki2 and the base slows down to rest on its own, without reversing.
name: hri_switched_pi
description: push the SEA handle 3 s with the switched PI law, release (decays to rest, Fig. 9)
robot: ../configs/sea_delta_amr.yaml
mission:
  type: collaborate
  hri: {translation: switched_pi, rotation: none}
  person:
    - {action: push, direction: [1, 0, 0], force: 20, duration: 3.0, ramp: 0.3}
    - {action: release, duration: 4.0}
  settle: 1.0
speed: 1
