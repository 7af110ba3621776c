# A round table on four legs near the rim: the legs block arcs and leave one place between each
# pair, each overlapping its neighbours' boxes (a round table's seats can conflict).
name: round_table_legs
description: >-
  Round kitchen table, 1.5 m across, 0.74 m high, on four 5 cm legs 0.60 m from the centre at
  45, 135, 225 and 315 deg. One narrow free place between each pair of legs.
round_tables:
  - {id: round, x_m: 0.0, y_m: 0.0, radius_m: 0.75, height_m: 0.74, top_thickness_m: 0.03,
     base: legs, leg_count: 4, leg_radius_m: 0.025, leg_offset_m: 0.60, leg_start_deg: 45.0}
viewpoints:
  - {name: "0", x_m: 0.0, y_m: -2.25, yaw_deg: 90.0}
wheelchair_start: {x_m: 0.0, y_m: -2.25, yaw_deg: 90.0}
