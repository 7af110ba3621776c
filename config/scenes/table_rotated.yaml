# A plain table turned 30 degrees in the world: checks that nothing assumes edges along the axes.
name: table_rotated
description: >-
  Table, 1.2 x 0.8 m, 0.74 m high, 5 cm legs 3 cm in from the edges, at (0.5, 0.3) turned 30
  deg. One free place on each long side; the 0.8 m ends are too narrow between the legs.
tables:
  # A four-seat kitchen table (48 x 32 in, 29 in high; ADA 28-34 in). Underside 0.71 m.
  - {id: table, kind: table, x_m: 0.5, y_m: 0.3, yaw_deg: 30.0, length_m: 1.2, width_m: 0.8,
     height_m: 0.74, top_thickness_m: 0.03, leg_size_m: 0.05, leg_inset_m: 0.03}
# "0": facing the front edge head-on (heading 120 deg = the table's 30 deg + 90), lens 1.7 m
# from it. "45" / "-45": turned 45 deg counter-clockwise / clockwise round the table centre.
viewpoints:
  - {name: "0", x_m: 1.4, y_m: -1.259, yaw_deg: 120.0}
  - {name: "45", x_m: 2.239, y_m: -0.166, yaw_deg: 165.0}
  - {name: "-45", x_m: 0.034, y_m: -1.439, yaw_deg: 75.0}
wheelchair_start: {x_m: 1.4, y_m: -1.259, yaw_deg: 120.0}
