# Collaborative mode, orientation hold (eq. 11, Fig. 10): a push along -y (world) held for the
# hold time turns the base to atan2(dy, dx) = -90 deg while it keeps sliding along -y.
name: hri_orientation_hold
description: hold a -y push on the SEA handle; the base slides and turns to -90 deg (Fig. 10)
robot: ../configs/sea_delta_amr.yaml
mission:
  type: collaborate
  hri: {translation: switched_pi, rotation: orientation_hold, hold_time: 1.0}
  person:
    - {action: push, direction: [0, -1, 0], force: 20, duration: 6.0, ramp: 0.3}
    - {action: release, duration: 3.0}
  settle: 1.0
speed: 1
