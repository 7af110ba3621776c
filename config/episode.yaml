# One docking episode (assist/episode.py).
perception: perceived       # perceived: the perception pipeline; oracle: the exact seats and solids
choose: nearest             # nearest free location, or intent (a user's joystick input picks it)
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
map_half_size_m: 6.0
brake_decel_mps2: 0.8
docked_position_tol_m: 0.03  # issue #5 target: 3 cm lateral, 2 deg heading
docked_heading_tol_deg: 2.0
record_hz: 10.0
sim_time_step_s: 0.004166666666666667   # 240 Hz, PyBullet's default
