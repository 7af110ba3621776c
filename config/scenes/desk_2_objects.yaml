# Paper, Table II, "Desk - 2 objects": the desk with a mug in front of the free knee space
# (an anchor that marks a real docking place) and a plate over the drawer pedestal (an anchor
# whose box is blocked: a true negative).
name: desk_2_objects
description: >-
  The office desk of `desk` (side panel, drawer pedestal, modesty panel, wall behind) with a
  mug in front of the free knee space and a plate above the pedestal.
tables:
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
      - {side: back, inset_m: 0.05, thickness_m: 0.018, bottom_m: 0.20}
    pedestals:
      - {end: right, width_m: 0.40, inset_m: 0.02}
objects:
  # Sizes of common tableware; both stand inside the paper's 2-15 cm band above the surface.
  - {id: mug, on: desk, kind: mug, x_m: -0.18, y_m: -0.17, radius_m: 0.045, height_m: 0.10}
  - {id: plate, on: desk, kind: plate, x_m: 0.52, y_m: -0.12, radius_m: 0.12, height_m: 0.025}
walls:
  - {id: wall_back, x0_m: -2.5, y0_m: 0.475, x1_m: 2.5, y1_m: 0.475, thickness_m: 0.10, height_m: 2.5}
viewpoints:
  - {name: "0", x_m: 0.0, y_m: -1.775, yaw_deg: 90.0}
  - {name: "45", x_m: 1.255, y_m: -1.255, yaw_deg: 135.0}
  - {name: "-45", x_m: -1.255, y_m: -1.255, yaw_deg: 45.0}
wheelchair_start: {x_m: 0.0, y_m: -1.775, yaw_deg: 90.0}
