# RobuTER/ULM mobile manipulator (Hentout et al., ICSIP'09; seeds/001_...).
# Lengths and angles carry their unit; everything is converted to SI when loaded.
name: robuter_ulm

arm:
  # Table 1: Modified Denavit-Hartenberg parameters (Khalil-Kleinfinger) of the ULM arm,
  # exactly as printed, row k = 1..7. `theta` names the joint variable of an actuated row,
  # or gives the constant angle of a fixed row (row 3). Limits are QMin/QMax of Table 1.
  mdh:
    length_unit: mm
    angle_unit: deg
    rows:
      - {k: 1, alpha: 0,   d: 290,    theta: q1, a: 0,   q_min: -95, q_max: 96}
      - {k: 2, alpha: 90,  d: 108.49, theta: q2, a: 0,   q_min: -24, q_max: 88}
      - {k: 3, alpha: -90, d: 113,    theta: 0,  a: 402}
      - {k: 4, alpha: 90,  d: 0,      theta: q3, a: 0,   q_min: -2,  q_max: 160}
      - {k: 5, alpha: 90,  d: 389,    theta: q4, a: 0,   q_min: -50, q_max: 107}
      - {k: 6, alpha: -90, d: 0,      theta: q5, a: 0,   q_min: -73, q_max: 40}
      - {k: 7, alpha: 90,  d: 220,    theta: q6, a: 0,   q_min: -91, q_max: 91}
  # Not in the paper: joint speed limits of a light arm of this class, used by the servos.
  max_velocity:
    angle_unit: deg
    values: [45, 45, 45, 60, 60, 90]   # [deg/s] per joint q1..q6
  # Not in the paper either: the acceleration limits a trajectory is timed within.
  max_acceleration:
    angle_unit: deg
    values: [90, 90, 90, 120, 120, 180]   # [deg/s^2] per joint q1..q6
  # Not in the paper: the pose the arm drives in, inside the base's footprint (10 cm in):
  # the paper's initial pose, whose fingers reach 4.6 cm past the footprint's front at
  # table height, with the wrist folded down (q5 -70 deg). HARA folds the arm into it
  # before it asks HMRA to move the base, unless the arm is inside the footprint already.
  travel:
    angle_unit: deg
    values: [0, 87, 0, 0, -70, 0]

# baseMarm: pose of the arm frame R_M in the base frame R_B (Section III.D: XM, YM, ZM).
# The text gives ZM = 52 cm, Fig. 4 prints 25 cm. We take the text: it is the value the
# kinematic model (eq. 25) is stated with, and with it the paper's grasp target (z = 25.3 mm
# in R_M, Section V.B) lies 12 + 52 + 2.5 = 66.5 cm above the floor, a table top, where
# 25 cm would put it at 39.5 cm. See docs/kinematics.md.
mount:
  length_unit: cm
  angle_unit: deg
  xyz: [3, 0, 52]
  rpy: [0, 0, 0]

base:
  type: differential
  length_unit: m
  # ZB = 12 cm: height of O_B, which lies on the driving wheels' axle (Section III.A), so
  # it is also the driving wheel radius the paper does not print.
  height: 0.12
  wheel_radius: 0.12
  # L, half the distance between the driving wheels: not printed; 0.29 m fits a base
  # about 0.68 m wide with the wheels inside its sides.
  half_track: 0.29
  # Odometric sensor on each driving wheel: a 500-line incremental encoder read in
  # quadrature (2000 counts per wheel revolution); not printed in the paper.
  encoder_counts: 2000
  # Footprint rectangle in R_B, used for collision checks of base placements.
  footprint:
    x: [-0.50, 0.50]
    y: [-0.34, 0.34]

gripper:
  # Two-finger electric gripper; the paper gives no numbers: a typical small gripper.
  length_unit: mm
  stroke: 80          # full opening between the fingers
  stroke_time: 1.0    # [s] open to closed
  # The fingers close along y of R_E. Along x, the paper's grasp orientation (Section V.B)
  # would put the lower finger 2 cm into the table top the cube stands on (docs/arm.md).
  axis: y

camera:
  # The CCD camera on the gripper (Section II); the paper gives no numbers. Its pose in the
  # end-effector frame R_E: 15 cm behind the tool point and 5 cm to the side, looking along
  # the approach axis z_E (OpenCV axes: z forward, x right, y down).
  mount: {length_unit: m, angle_unit: deg, xyz: [0.0, -0.05, -0.15], rpy: [0, 0, 0]}
  width: 320
  height: 240
  fx: 300.0
  fy: 300.0
  cx: 160.0
  cy: 120.0
  rate: 5.0   # [Hz] frames
