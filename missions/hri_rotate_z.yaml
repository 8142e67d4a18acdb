# Collaborative mode, rotation by z (eq. 10): pressing the handle down turns the base clockwise,
# lifting it turns it counter-clockwise.
name: hri_rotate_z
description: press the SEA handle 2 s, release, lift it 2 s (clockwise, then counter-clockwise)
robot: ../configs/sea_delta_amr.yaml
mission:
  type: collaborate
  hri: {translation: switched_pi, rotation: z}
  person:
    - {action: press, force: 15, duration: 2.0, ramp: 0.2}
    - {action: release, duration: 1.5}
    - {action: lift, force: 15, duration: 2.0, ramp: 0.2}
    - {action: release, duration: 1.5}
  settle: 1.0
speed: 1
