# A typical mid-wheel-drive powered wheelchair with its seated user, in the base frame:
# origin at the midpoint of the drive axle on the floor, x forward, y left, z up.
# Overall 1.10 m x 0.64 m, the size of common mid-wheel-drive chairs (e.g. 1.07-1.12 m long,
# 0.61-0.66 m wide); ADA 305.3 sizes the clear floor space for such a chair at 30 x 48 in.
track_m: 0.54               # drive-wheel centre planes
wheel_radius_m: 0.17        # 14 in drive wheels
wheel_width_m: 0.07
caster_radius_m: 0.06       # 5 in casters, modelled as frictionless spheres
caster_x_m: [0.40, -0.40]   # front and rear caster pairs (mid-wheel drive)
caster_half_track_m: 0.22
mass_kg: 150.0
user_mass_kg: 75.0
motor_max_torque_nm: 80.0   # per wheel, at the wheel after the gearbox
max_wheel_speed_radps: 10.0 # 1.7 m/s at the rim: a 6 km/h chair
wheel_friction: 1.0
front_m: 0.55               # axle to the footrest tip
rear_m: 0.55                # axle to the back of the base
half_width_m: 0.32
# Collision bodies of the chair and its user (x from x0 to x1, |y| <= half_width, z from z0 to z1).
# The knees top out at 0.64 m: under ADA's 27 in (0.686 m) knee clearance.
parts:
  - {name: base,     x0_m: -0.50, x1_m: 0.45, half_width_m: 0.30, z0_m: 0.08, z1_m: 0.40}
  - {name: seat,     x0_m: -0.25, x1_m: 0.20, half_width_m: 0.26, z0_m: 0.40, z1_m: 0.52}
  - {name: backrest, x0_m: -0.32, x1_m: -0.22, half_width_m: 0.24, z0_m: 0.52, z1_m: 1.00}
  - {name: footrest, x0_m: 0.38,  x1_m: 0.55, half_width_m: 0.20, z0_m: 0.06, z1_m: 0.16}
  - {name: shins,    x0_m: 0.30,  x1_m: 0.46, half_width_m: 0.18, z0_m: 0.16, z1_m: 0.55}
  - {name: knees,    x0_m: 0.05,  x1_m: 0.48, half_width_m: 0.20, z0_m: 0.52, z1_m: 0.64}
  - {name: torso,    x0_m: -0.22, x1_m: 0.02, half_width_m: 0.21, z0_m: 0.52, z1_m: 1.35}
# Docking: the footrest goes 0.38 m past the table edge, leaving the torso (front at +0.02 m)
# 0.15 m from the edge; the ADA knee space is 19 in (0.48 m) deep, so the knees (front at 0.48)
# stay inside it.
dock_insertion_m: 0.38
staging_distance_m: 0.80    # the last approach is a straight 0.8 m
