# Paper, Table II, "Table - 4 chairs": a dining table with two chairs pushed in under the long
# edges (those stretches blocked) and two pulled out at the ends.
name: table_4_chairs
description: >-
  Dining table, 1.8 x 1.0 m, 0.75 m high, four legs. Chairs pushed in at the front left and
  the back right block those stretches and, reaching 0.42 m under the top, the ends next to
  them; two chairs stand pulled out at the ends. Free knee space: one place at the front
  right and one at the back left, both with clear floor in front.
tables:
  # A six-seat dining table (72 x 40 in; 29.5 in high, inside ADA's 28-34 in). Underside at
  # 0.72 m clears ADA's 27 in (0.686 m) knee height. Legs 6 cm square, 4 cm in from the edges.
  - {id: table, kind: table, x_m: 0.0, y_m: 0.0, yaw_deg: 0.0, length_m: 1.8, width_m: 1.0,
     height_m: 0.75, top_thickness_m: 0.03, leg_size_m: 0.06, leg_inset_m: 0.04}
chairs:
  # Pushed in: the seat under the top, the backrest 1 cm outside the edge (a backrest is taller
  # than the table's underside, so it stops at the edge).
  - {id: chair_front_left, x_m: -0.45, y_m: -0.31, yaw_deg: 90.0}
  - {id: chair_back_right, x_m: 0.45, y_m: 0.31, yaw_deg: -90.0}
  # Pulled out at the ends: the seat's front 25 cm outside the edge, turned a little as people
  # leave them.
  - {id: chair_left_end, x_m: -1.375, y_m: 0.05, yaw_deg: -10.0}
  - {id: chair_right_end, x_m: 1.375, y_m: -0.05, yaw_deg: 170.0}
# Viewpoints: "0" faces the front (long) edge head-on with the lens 1.9 m from it, so the whole
# edge spans 51 of the camera's 57 degrees and the back edge is 2.9 m away (paper: ~3 m working
# range). "45" and "-45" turn that position 45 degrees counter-clockwise / clockwise round the
# table centre, still looking at the centre: the camera sees the front edge, one end and the
# corner between them (paper, Table I).
viewpoints:
  - {name: "0", x_m: 0.0, y_m: -2.1, yaw_deg: 90.0}
  - {name: "45", x_m: 1.485, y_m: -1.485, yaw_deg: 135.0}
  - {name: "-45", x_m: -1.485, y_m: -1.485, yaw_deg: 45.0}
wheelchair_start: {x_m: 0.0, y_m: -2.1, yaw_deg: 90.0}
