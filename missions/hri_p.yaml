# Collaborative mode, P law (Sutthi et al. eq. 7, Fig. 7): a person pushes the handle forward
# with 20 N for 3 s and lets go; the base moves only while pushed, and the spring's rebound
# after the release swings the velocity command through zero before it settles.
name: hri_p
description: push the SEA handle 3 s with the P law, release (the swing of Fig. 7)
robot: ../configs/sea_delta_amr.yaml
mission:
  type: collaborate
  hri: {translation: p, rotation: none}
  person:
    - {action: push, direction: [1, 0, 0], force: 20, duration: 3.0, ramp: 0.3}
    - {action: release, duration: 3.0}
  settle: 1.0
speed: 1
