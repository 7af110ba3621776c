# Paper, Table II, "Circular table - 2 objects, 3 chairs": a plate marks the free place at the
# front right; a bowl sits in front of a chair pushed in at the front left (its box is blocked:
# a true negative); two chairs are pulled out at the back.
name: round_table_2_objects_3_chairs
description: >-
  Round table, 1.5 m across, 0.74 m high, on a pedestal with a 0.25 m foot. A chair pushed in
  at the front left with a bowl in front of it, a plate in front of the free place at the
  front right, and two chairs pulled out at the back.
round_tables:
  # A 60 in round table: radius - 0.4826 = 0.27 m clears the 0.25 m foot; two boxes round the
  # rim need 109.9 deg between them (3 places round a free rim). Underside 0.71 m.
  - {id: round, x_m: 0.0, y_m: 0.0, radius_m: 0.75, height_m: 0.74, top_thickness_m: 0.03,
     base: pedestal, pedestal_radius_m: 0.06, foot_radius_m: 0.25, foot_height_m: 0.03}
chairs:
  # Pushed in at 215 deg: backrest 1 cm outside the rim (seat centre 0.565 m from the centre).
  - {id: chair_front_left, x_m: -0.463, y_m: -0.324, yaw_deg: 35.0}
  # Pulled out at 60 and 130 deg: seat fronts 0.19 m outside the rim.
  - {id: chair_back_right, x_m: 0.583, y_m: 1.009, yaw_deg: -120.0}
  - {id: chair_back_left, x_m: -0.749, y_m: 0.892, yaw_deg: -50.0}
objects:
  # 0.5 m from the centre: at -34 deg in front of the free place, at 215 deg in front of the chair.
  - {id: plate, on: round, kind: plate, x_m: 0.41, y_m: -0.28, radius_m: 0.12, height_m: 0.025}
  - {id: bowl, on: round, kind: bowl, x_m: -0.41, y_m: -0.29, radius_m: 0.08, height_m: 0.06}
# "0": facing the table centre from the front, the lens 1.8 m from the rim.
viewpoints:
  - {name: "0", x_m: 0.0, y_m: -2.25, yaw_deg: 90.0}
wheelchair_start: {x_m: 0.0, y_m: -2.25, yaw_deg: 90.0}
