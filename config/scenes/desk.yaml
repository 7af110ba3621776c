# Paper, Table II, "Desk": a desk with a drawer pedestal and a modesty panel, so only part of
# the front is free.
name: desk
description: >-
  Office desk, 1.5 x 0.75 m, 0.74 m high, against a wall: a side panel at the left end, a
  drawer pedestal 0.40 m wide at the right end and a modesty panel at the back. One free
  place at the front, between the side panel and the pedestal.
tables:
  # 60 x 30 in, 29 in high (ADA 28-34 in); underside 0.71 m, above the 27 in knee height.
  # No legs: the side panel and the pedestal carry the top.
  - id: desk
    kind: desk
    x_m: 0.0
    y_m: 0.0
    length_m: 1.5
    width_m: 0.75
    height_m: 0.74
    top_thickness_m: 0.03
    leg_size_m: 0.0
    panels:
      - {side: left, inset_m: 0.0, thickness_m: 0.025, bottom_m: 0.0}
      # Modesty panels stop above the floor; 0.20 m is well inside the box's 26 in.
      - {side: back, inset_m: 0.05, thickness_m: 0.018, bottom_m: 0.20}
    pedestals:
      - {end: right, width_m: 0.40, inset_m: 0.02}
walls:
  - {id: wall_back, x0_m: -2.5, y0_m: 0.475, x1_m: 2.5, y1_m: 0.475, thickness_m: 0.10, height_m: 2.5}
# "0": the lens 1.7 m from the front edge, facing it head-on (the 1.5 m edge spans 48 deg of
# 57). "45" / "-45": that position turned 45 deg counter-clockwise / clockwise round the desk
# centre, looking at the centre (paper, Table I offsets).
viewpoints:
  - {name: "0", x_m: 0.0, y_m: -1.775, yaw_deg: 90.0}
  - {name: "45", x_m: 1.255, y_m: -1.255, yaw_deg: 135.0}
  - {name: "-45", x_m: -1.255, y_m: -1.255, yaw_deg: 45.0}
wheelchair_start: {x_m: 0.0, y_m: -1.775, yaw_deg: 90.0}
