# SEA-delta human-robot interface on a holonomic AMR (Sutthi et al., seeds/000_...).
# The paper prints no dimensions: these are ours, for a hand-sized collaborative handle
# (a 0.3 m wide base plate at about hip height, a palm-sized platform).
name: sea_delta_amr

delta:
  length_unit: mm
  angle_unit: deg
  f: 100          # base radius: centre to a motor axis (a radius, not the triangle's side)
  e: 35           # platform radius: centre to a forearm joint
  rf: 120         # upper arm (proximal link)
  re: 300         # forearm (parallelogram)
  leg_angles: [-90, 30, 150]   # leg 1 on -y, as in eq. (2)
  theta_min: -40  # 0 = upper arm horizontal, positive down
  theta_max: 85
  neutral: 30     # rest pose of the handle: platform about 0.33 m below the base

# Springs and travel measure more than the 140 N protective stop in every direction before
# a mechanical stop: the weakest direction (+y) reaches its stops at about
# 177 N, and 20 N deflects the handle 10.8 mm (docs/hri.md, "The springs").
sea:
  angle_unit: deg
  stiffness: 56.0             # [N m/rad] torsion spring between yoke and proximal link
  encoder_counts_yoke: 16384  # 14-bit absolute encoders on both sides of the spring
  encoder_counts_proximal: 16384
  max_deflection: 30          # mechanical stop of the spring
  handle_mass: 0.6            # [kg] platform, force plate and grip (LARA tares it at start)

# Mecanum base (rollers at 45 deg, X layout); an omni variant:
#   base: {type: omni, length_unit: m, wheel_radius: 0.05, base_radius: 0.22, n_wheels: 3}
base:
  type: mecanum
  length_unit: m
  height: 0.10
  wheel_radius: 0.0635      # 5-inch wheels
  half_length: 0.22         # centre to front axle
  half_width: 0.20          # centre to a wheel's contact, sideways
  encoder_counts: 4096
  footprint:
    x: [-0.30, 0.30]
    y: [-0.26, 0.26]

# Pose of the delta's base frame in the AMR's base frame: upside down, base plate 0.9 m up
# (the delta hangs below its base plate; its z axis points up, so the platform is below).
mount:
  length_unit: m
  angle_unit: deg
  xyz: [0.0, 0.0, 0.90]
  rpy: [0, 0, 0]

# Collaborative mode (the HRI issue's controllers): defaults cite ISO 10218-1 (0.25 m/s)
# and ISO/TS 15066 (140 N, hand).
hri:
  rate: 500
  translation: switched_pi
  rotation: none
  input: force              # the laws read the measured push / the handle's stiffness (1860 N/m)
  kp: 10.0                  # [1/s] 20 N: 0.11 m/s; the 0.25 m/s cap from about 47 N
  ki: 5.0
  ki_decay: 2.0
  e_tol: 0.003              # [m] about 6 N
  kp_rotation: 15.0
  hold_time: 1.0
  deadband: 0.002
  max_speed: 0.25
  max_angular_speed: 0.5
  max_acceleration: 2.0     # [m/s^2] quick enough to follow the hand (and show the swing of eq. 7)
  force_limit: 140
  stale_after: 0.05

# LMRA's collision monitor: a person steers this base, no planner places it, so it stops
# 5 cm from what it sees (the default, 3 cm, sits under the 5 cm a placement clears).
collision_monitor:
  stop_margin: 0.05
