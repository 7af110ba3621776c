# Paper, Table II, "Circular table - 3 chairs": from the viewpoint, one free place at the front
# between two chairs pushed in (two blocked stretches); the third chair is pulled out at the back.
name: round_table_3_chairs
description: >-
  Round table, 1.8 m across, 0.74 m high, on a pedestal with a 0.30 m foot. Two chairs pushed
  in at the front left and front right, one pulled out at the back. Free knee space: one
  place at the front between the chairs and two at the back.
round_tables:
  # A 72 in round table. The paper's box (30 in wide, 19 in deep) needs the foot (radius 0.30)
  # inside the box's inner face: radius - 0.4826 = 0.42 m clears it, and two boxes round the
  # rim need 84.8 deg between them (4 places round a free rim). Underside 0.71 m.
  - {id: round, x_m: 0.0, y_m: 0.0, radius_m: 0.9, height_m: 0.74, top_thickness_m: 0.03,
     base: pedestal, pedestal_radius_m: 0.06, foot_radius_m: 0.30, foot_height_m: 0.03}
chairs:
  # Pushed in: facing the centre, the backrest's inner face 1 cm outside the rim (radius 0.715
  # to the seat centre); at 200 and 340 deg round the centre.
  - {id: chair_front_left, x_m: -0.672, y_m: -0.245, yaw_deg: 20.0}
  - {id: chair_front_right, x_m: 0.672, y_m: -0.245, yaw_deg: 160.0}
  # Pulled out at 90 deg: the seat's front 0.29 m outside the rim.
  - {id: chair_back, x_m: 0.0, y_m: 1.215, yaw_deg: -90.0}
# "0": facing the table centre from the front, the lens 1.8 m from the rim.
viewpoints:
  - {name: "0", x_m: 0.0, y_m: -2.4, yaw_deg: 90.0}
wheelchair_start: {x_m: 0.0, y_m: -2.4, yaw_deg: 90.0}
