# Planner: obstacle grid, Reeds-Shepp search, path cost, Ruckig timing, replanning (planning/config.py).
grid:
  # 2.5 cm cells: a 5-6 cm table leg covers 2-3 cells, and a map of a 10 x 10 m room is 400 x 400
  # cells (a 1 ms distance transform).
  resolution_m: 0.025
  # Points below 3 cm are floor. ADA 303.2-303.3 lets a wheelchair route have level changes up to
  # 13 mm (6 mm vertical plus a bevel), so anything lower is rolled over; 3 cm leaves room for the
  # Kinect's depth noise on the floor (sigma ~ 1.4e-3 z^2 along the ray; at 4 m range the ray is
  # 18 deg below horizontal, so ~7 mm in height: 3 cm is over 4 sigma).
  floor_clearance_m: 0.03
  # LOW below, HIGH above. ADA 306.3 knee clearance is 27 in (0.686 m); the chair's knees
  # (config/wheelchair.yaml) top out at 0.64 m. 0.66 m lies between: a table top whose underside
  # is at ADA height lands in HIGH (knees and footrest pass under), anything lower in LOW.
  knee_height_m: 0.66
  # The tallest body part (torso and head) reaches 1.35 m; 15 cm more covers posture and depth
  # noise. Points above (shelves, lamps, ceiling) cannot touch the chair or the user.
  head_height_m: 1.50
  # A cell needs two points (over all merged frames), so one stray depth return does not block it.
  # Real obstacles give far more: at 4 m a Kinect pixel spans 6 mm (57 deg / 640 px), so a 2.5 cm
  # cell of a leg's face is 4 pixel columns wide over the leg's whole height.
  min_points_per_cell: 2
  # What the map believes when frames disagree (planning/free_space.py: OccupancyGrid.with_rays applies
  # OctoMap's per-scan update, Hornung et al. 2013, in counts of points). A hit adds its points, up to
  # 6; a frame whose rays pass through what was seen in a cell, with no hit in or next to it, takes 1
  # away, so a cell seen solid is free after 5 such frames: 2.5 s of the 2 Hz monitor
  # (config/episode.yaml) after a person walked away. Measured over the 10 docking starts of desk,
  # table_4_chairs, workbench and round_table_3_chairs (seed 0, 230 frames):
  # of the 37,973 cells of the scenes' own solids the map held occupied, 13 were ever cleared (101
  # cell-frames: 9 partial cells of chair seats the camera sees under, 3 table-top cells, 1 wall cell);
  # taking 2 away (free after 3 frames) cleared 43 (226 cell-frames). OctoMap's default clamping takes
  # about 9 misses (3.5 / 0.4 in log-odds).
  max_points_per_cell: 6.0
  miss_points_per_frame: 1.0
  # A cell within one cell of a hit in the same frame is not cleared by that frame: rays pass through
  # the free part of a cell that a leg or a seat's edge only partly covers while the solid's other
  # cells are hit, and a ray grazing a table top passes over the cell just before its own hit. Without
  # it the same measurement cleared 171 cells of static solids (83 table-top, 75 seat; 1061
  # cell-frames), with it 13. A body that walked away is hit nowhere near its old cells.
  hit_protects_cells: 1
  # The camera's rays: every 4th column and 8th row of a 640 x 480 frame (every 2nd and 4th at the
  # monitor's 320 x 240), and its last row and column, so at the Kinect's 4 m range they lie 2.5 cm (a
  # cell) apart across and 5 cm up and down (57 x 43 deg over the pixels). The hits come from every
  # pixel; the rays only clear and mark cells seen. On the first 640 x 480 frame of table_4_chairs the
  # low layer is seen in 10,289 cells (92 % of the 11,225 that rays to every pixel see; 88 % of the rest
  # lie beyond 3 m, and 2 within 1 m); rows every 2.5 cm see 10,634 with twice the rays, every 10 cm
  # 9,779. Near the camera the rays crowd (a cell at 1 m is crossed by ~40), so rays off the coarser
  # lattices begin farther out (assist/docking/map_update.py lattice_start_m): 200,000 samples a frame
  # rather than 667,000 for 99 % of the cells. 18-24 ms a frame on this machine when quiet, a median
  # 35 ms in the loop with the machine's two cores shared four ways.
  ray_spacing_m: 0.025
  ray_row_spacing_m: 0.05
  # Space no sensor has seen is an obstacle to the planner and the safety filter (the mast camera sees
  # neither behind nor beside the chair); true gives back the map before issue #16, where it was free.
  # Maps of a whole scene's solids (dockassist plan, the clearance metric) know every cell either way.
  unknown_is_free: false
  # 16 M cells = 100 x 100 m at 2.5 cm (2 x 64 MB of counts): a guard against a typo in bounds.
  max_cells: 16000000
  # A map built for a whole scene reaches this far past its furniture and the chair's poses: the
  # chair's reach (0.64 m) plus room for a Reeds-Shepp turn (2 x 0.5 m radius) around the outside.
  scene_margin_m: 1.7
search:
  # Radius of the axle midpoint's arcs. Measured over the three bench scenes (assist/commands/
  # _bench_planning.py; 48 typical and 48 anywhere starts 2-3 m from a seat, all solved): median drive
  # time of the timed trajectories, typical / anywhere starts, per scene:
  #   0.3 m: 14.2 13.8 10.9 / 21.9 18.8 22.2 s    0.4 m: 12.4 12.0 9.7 / 19.0 16.7 19.4 s
  #   0.5 m: 11.4 11.3 9.1 / 16.5 15.6 18.4 s     0.65 m: 10.6 11.0 8.7 / 16.9 16.8 20.8 s
  #   0.8 m: 11.9 12.7 8.9 / 17.7 18.7 19.5 s
  # Small radii slow every arc (speed cap omega_max * r); large ones lengthen paths and need more
  # searches. 0.5 m is best overall. A 180 deg forward turn then sweeps 2 * hypot(0.5 + 0.32, 0.55)
  # = 1.97 m; tighter turns use Reeds-Shepp's cusps.
  turning_radius_m: 0.5
  # RRTConnect reached its first solution fastest on the Reeds-Shepp problems in deps.md (1.3-2.1 ms
  # median); paths are shortened afterwards by OMPL's simplifier and by choosing among several runs.
  planner: RRTConnect
  # Worst case for one query (a user waits at most this long for "no path").
  time_budget_s: 1.0
  # Solutions to pick the cheapest from. Bench, 18 queries that needed a search: 1 run gave a mean
  # cost of 13.4 m (29.2 s drive), 2 runs 10.6 m (25.9 s), 3 runs 10.8 m (26.4 s); the 90th
  # percentile of planning time grew from 32 to 56 to 132 ms.
  runs: 2
  # OMPL's full simplifySolution ignores its time limit for one round (35-65 ms, ~9000 checks per
  # path on table_4_chairs); "fast" runs three of its steps once (1-4 ms) and the planner adds direct
  # curves from the last waypoints to the goal. simplify_time_s applies to "full" only.
  simplify: fast
  simplify_time_s: 0.05
  # OMPL checks its motions every half cell; the returned path is sampled every cell and its
  # trajectory is checked at every sample (and between, where the footprint moves over a cell).
  check_step_m: 0.0125
  sample_step_m: 0.025
  # Run-ups tried as direct candidates: reach a point 0.4 or 0.8 m behind the staging pose and drive
  # straight on, which turns a reverse arrival (cusp at the staging pose) into a forward one.
  staging_extensions_m: [0.4, 0.8]
  # Points past the staging pose where a direct curve may join the straight final approach. From
  # starts close to the seat the curve otherwise has too little room for its sideways S: 0.29 m
  # across at the 0.5 m radius takes 0.71 m of run, so it reverses or loops. Measured over 180
  # starts 1.2-3 m in front of the seats of the three bench scenes: median drive 10.7 s with no
  # joins, 9.2 s with 0.2 m, 8.8 s with 0.15 and 0.3 m; plans with a gear change 49 -> 27 -> 23.
  # 0.2 m keeps the join 0.1 m inside config/episode.yaml's 0.3 m refine window: half a second at
  # the 0.2 m/s approach speed, so the 2 Hz monitor looks at least once on the line before the
  # window closes.
  approach_joins_m: [0.2]
  try_forward_only: true
  direct_first: true        # false: always run OMPL (to study the search alone)
  seed: 7
cost:
  # Reversing runs at half the forward speed (timing below), so a reverse metre takes as long as
  # two forward metres: weight 1.0 extra. It also penalises driving blind backwards.
  reverse_weight: 1.0
  # A gear change means a full stop and restart. With Ruckig at the forward limits below, two
  # rest-to-rest moves of L/2 take 2.0 s longer than one move of L (1.5 s at the 0.4 m/s arc cap),
  # i.e. 1.2 m of driving at 0.6 m/s.
  cusp_penalty_m: 1.2
timing:
  rate_hz: 50.0             # the tracking controller's rate
  # 0.8 rad/s: with the 0.5 m turning radius the speed on arcs is capped at 0.4 m/s and the lateral
  # acceleration at omega^2 * r = 0.32 m/s^2.
  omega_max_radps: 0.8
  # 0.6 m/s near furniture: half of walking pace (1.2-1.4 m/s) and a third of the chair's 1.7 m/s
  # top speed (config/wheelchair.yaml); 0.4 m/s^2 and 0.8 m/s^3 reach it in 2.25 s over 0.7 m.
  forward: {v_max_mps: 0.6, a_max_mps2: 0.4, j_max_mps3: 0.8}
  # Reverse: the user cannot see behind; half the forward speed, gentler acceleration.
  reverse: {v_max_mps: 0.3, a_max_mps2: 0.3, j_max_mps3: 0.6}
  # Final approach under the table edge (0.8 m from the staging pose): a third of the forward speed,
  # so a wrong dock pose can be corrected by a fresh perception before the knees reach the edge.
  approach: {v_max_mps: 0.2, a_max_mps2: 0.2, j_max_mps3: 0.4}
replan:
  # Keep the current trajectory when the refined dock pose moved less than 3 cm / 3 deg: well under
  # the 0.10 m / 10 deg tolerance the ground truth gives a correct detection (docs/architecture.md).
  goal_tolerance_m: 0.03
  goal_tolerance_deg: 3.0
  # A chair farther than 10 cm from where its trajectory says it should be gets a new plan.
  tracking_tolerance_m: 0.10
  # A chair already on the approach line (within 3 cm / 3 deg) drives straight in.
  on_approach_tolerance_m: 0.03
  on_approach_tolerance_deg: 3.0
