# Trajectory tracking (assist/docking/controller.py, Kanayama et al. 1990, "A stable tracking control
# method for an autonomous mobile robot").
rate_hz: 50.0           # a powered-wheelchair controller's usual 50 Hz loop; the planner samples at the same rate
# Gains: critically damped along-track (K_x), and K_y = K_theta^2 / 4 for a critically damped
# cross-track response at the reference speed (Kanayama's linearisation); K_theta = 7 /m gives a
# 0.3 m settling distance (~1.5 s at the 0.2 m/s approach speed, config/planner.yaml).
k_x_per_s: 2.0
k_y_per_m2: 12.0
k_theta_per_m: 7.0
max_speed_mps: 0.8      # above the planner's 0.6 m/s so feedback has headroom
max_turn_radps: 1.2     # above the planner's 0.8 rad/s, same reason
# Settling after the trajectory ends: a straight creep along the chair's heading removes the
# along-track error only (assist/docking/controller.py settle). 1 cm is a third of the 3 cm docking target
# (config/episode.yaml); cross-track and heading errors are judged by the episode, never steered out here.
settle_position_m: 0.01
settle_timeout_s: 3.0
settle_speed_mps: 0.05
