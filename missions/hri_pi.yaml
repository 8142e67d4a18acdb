# Collaborative mode, PI law (eq. 8, Fig. 8): after the release the integral keeps the base
# moving at a constant speed (and a person would find it hard to stop).
name: hri_pi
description: push the SEA handle 3 s with the PI law, release (the base keeps moving, Fig. 8)
robot: ../configs/sea_delta_amr.yaml
mission:
  type: collaborate
  hri: {translation: pi, rotation: none}
  person:
    - {action: push, direction: [1, 0, 0], force: 20, duration: 3.0, ramp: 0.3}
    - {action: release, duration: 3.0}
  settle: 0.0
speed: 1
