# One docking episode (assist/docking/episode.py).
perception: perceived       # perceived: the perception pipeline; oracle: the exact seats and solids
allow_unobserved: false     # never drive to a location whose knee space the camera did not see
retries: 2
timeout_s: 120.0
# Re-perception while driving: 2 Hz at 320 x 240 costs ~20 ms render + perception per frame
# (dockassist bench) and sees an obstacle 0.3 m ahead before the chair, at 0.6 m/s, reaches it.
monitor_hz: 2.0
monitor_width_px: 320
monitor_height_px: 240
refine: true
# A re-perceived location refines the chosen one when it lies within the scoring tolerance of a
# correct detection (0.10 m, 10 deg: docs/architecture.md) three times over.
match_distance_m: 0.30
match_heading_deg: 20.0
refine_max_shift_m: 0.15
# Refine once, on reaching the staging pose (assist/docking/episode.py _refine_due): there the dock pose's
# error across the edge measured 0.3-0.5 cm and < 0.7 deg over six shipped scenes, against 1.5-3 cm and
# up to 5 deg from 1-1.5 m further back. The monitor runs at 2 Hz, so the chair is at most 0.1 m past the
# staging pose (at the 0.2 m/s approach speed) when it looks; 0.3 m past it the error is still 0.1-0.2 cm,
# and the front is then still 0.12 m short of the edge.
refine_window_m: 0.3
map_half_size_m: 6.0
# Obstacle evidence from each frame (assist/docking/map_update.py map_points). The camera pose comes from 2-D
# odometry, but the body pitches 0.1-0.3 deg on its casters when it speeds up or brakes: at 3.5 m that
# lifts the floor by 1-2 cm, and its noise tail then crosses the planner's 3 cm floor clearance, leaving
# phantom obstacles in the merged map that stopped the chair for nothing (5 of 6 seeds driving round
# round_table_legs to its far seat). Each frame is levelled on the floor it sees: points within 6 cm
# of z = 0 (a 0.75 deg pitch error at 4.5 m) give the plane, 500 of them at least (a 320 x 240 frame
# holds ~30000 floor points).
map_level_on_floor: true
floor_fit_band_m: 0.06
floor_fit_min_points: 500
# A fit is trusted up to 1 deg of tilt (three times the body's largest measured pitch, 0.3 deg) and 2 cm
# of height (the camera's height varied by 1.5 mm): near a table the camera sees little floor and the
# foot of a pedestal inside the band once tilted a fit by 17 deg; such frames are merged unlevelled.
floor_fit_max_tilt_deg: 1.0
floor_fit_max_offset_m: 0.02
# Then points lower than 5 sigma of the Kinect's axial noise plus half a disparity step (as height, at
# their range) are dropped as floor: one-sided 5 sigma is 3e-7 per point, so even the ~10^6 far floor
# points of an episode leave no cell with the two points that make it occupied.
floor_noise_sigmas: 5.0
brake_decel_mps2: 0.8
# Sensor faults (assist/docking/sensing.py frame_fault). Over the 41 starts of the 12 shipped scenes
# a 320 x 240 monitor frame had at least 80 % valid pixels (two_tables, view 0, the least); a
# quarter of that is no view of the room. A frame older than one monitor period (2 Hz) describes a
# world the chair left 0.2 m behind at its 0.4 m/s approach speed.
frame_min_valid_fraction: 0.2
frame_max_age_s: 0.5
# How long a stopped chair waits for its camera before it gives up (sensor_fault). Camera blackouts
# of up to 3 s while driving are the case the chair must ride out (issue #16).
sensor_fault_wait_s: 3.0
docked_position_tol_m: 0.03  # issue #5 target: 3 cm lateral, 2 deg heading
docked_heading_tol_deg: 2.0
record_hz: 10.0
sim_time_step_s: 0.004166666666666667   # 240 Hz, PyBullet's default
