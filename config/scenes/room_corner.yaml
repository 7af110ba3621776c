# A table in the corner of a room: free knee space whose ADA clear floor space is cut off by the
# walls (floor_clear false), and walls in the depth image behind the table.
name: room_corner
description: >-
  A 6 x 5.5 m room. The dining table (1.8 x 1.0 m, 0.75 m high) stands in the back-left
  corner, 10 cm from the back wall and 15 cm from the left wall. A chair is pulled out at the
  front right and one pushed in at the right end. One free place at the front; the back and
  left-end places are free under the table but the walls leave no room to approach them.
tables:
  - {id: table, kind: table, x_m: -1.9, y_m: 1.85, length_m: 1.8, width_m: 1.0, height_m: 0.75,
     top_thickness_m: 0.03, leg_size_m: 0.06, leg_inset_m: 0.04}
chairs:
  - {id: chair_front, x_m: -1.30, y_m: 0.87, yaw_deg: 95.0}
  # Pushed in at the right end (facing -x), the backrest 1 cm outside the edge.
  - {id: chair_end, x_m: -1.185, y_m: 1.85, yaw_deg: 180.0}
walls:
  # Inner faces at x = -2.95 / 2.95 and y = -2.95 / 2.45 (walls 10 cm thick).
  - {id: wall_back, x0_m: -3.0, y0_m: 2.5, x1_m: 3.0, y1_m: 2.5}
  - {id: wall_left, x0_m: -3.0, y0_m: -3.05, x1_m: -3.0, y1_m: 2.45}
  - {id: wall_right, x0_m: 3.0, y0_m: -3.05, x1_m: 3.0, y1_m: 2.45}
  - {id: wall_front, x0_m: -2.95, y0_m: -3.0, x1_m: 2.95, y1_m: -3.0}
# "0": facing the front edge, lens 1.9 m from it; "45": turned 45 deg counter-clockwise round the
# table centre (the clockwise turn would put the chair in the left wall).
viewpoints:
  - {name: "0", x_m: -1.9, y_m: -0.25, yaw_deg: 90.0}
  - {name: "45", x_m: -0.415, y_m: 0.365, yaw_deg: 135.0}
wheelchair_start: {x_m: -1.9, y_m: -0.25, yaw_deg: 90.0}
