# Two docking structures in one view: which table the user means is the intent stage's question.
name: two_tables
description: >-
  A rectangular table (1.4 x 0.8 m) and a round table (1.5 m across, pedestal) side by side,
  1.0 m apart, both 0.74 m high. Viewpoint "0" sees both from 3.2 m; "table" and "round"
  face each one from 1.7-1.8 m.
tables:
  # Legs 5 cm, 3 cm in: the 1.4 m long sides hold one place each (0.63 m of box-centre travel).
  - {id: table, kind: table, x_m: -1.2, y_m: 0.0, length_m: 1.4, width_m: 0.8, height_m: 0.74,
     top_thickness_m: 0.03, leg_size_m: 0.05, leg_inset_m: 0.03}
round_tables:
  # As in round_table_2_objects_3_chairs: 60 in across, a 0.25 m foot inside the box's inner face.
  - {id: round, x_m: 1.0, y_m: 0.2, radius_m: 0.75, height_m: 0.74, top_thickness_m: 0.03,
     base: pedestal, pedestal_radius_m: 0.06, foot_radius_m: 0.25, foot_height_m: 0.03}
viewpoints:
  - {name: "0", x_m: -0.1, y_m: -2.95, yaw_deg: 90.0}
  - {name: table, x_m: -1.2, y_m: -1.8, yaw_deg: 90.0}
  - {name: round, x_m: 1.0, y_m: -2.05, yaw_deg: 90.0}
wheelchair_start: {x_m: -0.1, y_m: -2.95, yaw_deg: 90.0}
