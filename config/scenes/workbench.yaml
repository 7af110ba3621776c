# Paper, Table II, "Workbench": a long bench against a wall with room for two along the front.
name: workbench
description: >-
  Workbench, 2.4 x 0.76 m, 0.81 m high (32 in, inside ADA's 28-34 in), four legs and a back panel,
  against a wall. Two free places along the front; the ends are too narrow between the legs.
tables:
  # 96 x 30 in, 32 in high: the mast camera (1.30 m, 30 deg down) sees a 0.81 m top out to
  # 3.3 m, so from 2.3 m the whole top is in view (at 34 in its back edge would drop out of the
  # image). Underside 0.77 m. Legs 7 cm square, 3 cm in; the back panel braces the frame
  # from 0.10 m up, so the back edge is blocked (it faces the wall anyway).
  - id: bench
    kind: workbench
    x_m: 0.0
    y_m: 0.0
    length_m: 2.4
    width_m: 0.76
    height_m: 0.81
    top_thickness_m: 0.04
    leg_size_m: 0.07
    leg_inset_m: 0.03
    panels:
      - {side: back, inset_m: 0.03, thickness_m: 0.018, bottom_m: 0.10}
walls:
  - {id: wall_back, x0_m: -3.0, y0_m: 0.48, x1_m: 3.0, y1_m: 0.48, thickness_m: 0.10, height_m: 2.5}
# "0": the lens 2.3 m from the front edge (the 2.4 m edge spans 55 of 57 deg; back edge 3.1 m).
# "45" / "-45": turned 45 deg counter-clockwise / clockwise round the bench centre, looking at it.
viewpoints:
  - {name: "0", x_m: 0.0, y_m: -2.38, yaw_deg: 90.0}
  - {name: "45", x_m: 1.683, y_m: -1.683, yaw_deg: 135.0}
  - {name: "-45", x_m: -1.683, y_m: -1.683, yaw_deg: 45.0}
wheelchair_start: {x_m: 0.0, y_m: -2.38, yaw_deg: 90.0}
