# Intent inference and shared control (assist/intent.py, assist/shared_control.py; field
# meanings in assist/intent_config.py and docs/users.md).
#
# Where a number below is a modelling choice, it says so. "Measured" means a sweep over 200
# random synthetic layouts (1-3 rectangular tables with 1-3 docking sides each, 2-10 docking
# locations, the chair starting 2.5-5 m away on the approach side of its target) driven by the
# `steer` scripted user on a unicycle chair at 50 Hz; the numbers are in the comments.

joystick:
  # Modelling choice: a tenth of the throw, the order of the neutral play of proportional
  # wheelchair joysticks; raise it for users whose hand rests heavily on the stick.
  dead_zone: 0.10
  # An indoor drive profile for docking: 0.8 m/s (2.9 km/h), well under the chair's 1.7 m/s
  # top speed (config/wheelchair.yaml); reverse at half that (modelling choice: a slower
  # reverse, since the user cannot see behind).
  max_forward_mps: 0.80
  max_reverse_mps: 0.40
  # 1 rad/s on the spot is 0.27 m/s at each drive wheel (0.54 m track): a calm turn.
  max_turn_radps: 1.00
  # The control loop's rate (modelling choice; the belief and blend are rate-independent).
  rate_hz: 50.0

switch:
  # Sip-and-puff style: a hard puff latches forward, a sip ends it; turns and reverse act
  # only while held (safety: nothing but forward keeps going without the user).
  forward_level: 0.6
  reverse_level: 0.5
  turn_level: 0.5
  forward_mode: latching
  reverse_mode: momentary
  turn_mode: momentary

belief:
  # Boltzmann rationality (Dragan & Srinivasa 2013; Javdani et al. 2015): nats of evidence per
  # metre of cost-to-go a command gains. Measured trade-off: 2.0 committed to a wrong location
  # before arrival less often but left more episodes uncommitted; 4.5 committed sooner and wrong
  # about twice as often; 3.0 sits between.
  beta_per_m: 3.0
  # Low-pass (time constant) on the stick before it is read as evidence. Measured: without it, a
  # user with noise 0.25 and a 0.15 tremor had the right location on top at arrival in 49 % of
  # episodes; with 0.5 s, 86 % (as a noise-free user). Intent changes more slowly than this.
  smoothing_s: 0.5
  # Look-ahead over which a command's effect on the cost is measured (the likelihood is then a
  # rate, independent of the sampling rate). Modelling choice: about one reaction time.
  horizon_s: 0.5
  # Default cost-to-go: distance to go + heading_weight_m * (1 - cos heading error).
  # (1 - cos) is smooth at zero, so jitter around the right heading is not evidence against the
  # location being aimed at. Measured: 0.5 gave the best location at arrival (86 %) but
  # followed a change of mind slowly (median 2.4 s to the new top); 1.0 followed it in 1.5-2 s
  # but fell to 74 % at arrival; 0.7 is between.
  heading_weight_m: 0.7
  # Pure-pursuit carrot (modelling choice), and the offset from the approach line that counts
  # as plain distance (the chair's half width, 0.32 m); beyond it each metre of offset counts
  # side_factor times, since joining the line from the side takes a turn, a drive and a turn.
  # Measured: with a hard corridor instead (off the line meant back to the staging pose) the
  # right location was on top at arrival in 79 % of episodes; with this, 99 %.
  lookahead_m: 0.5
  corridor_m: 0.3
  side_factor: 3.0
  # Routes around a table edge keep this clear of its ends: the chair's half width plus 3 cm.
  clearance_m: 0.35
  # Half the paper's box width (30 in): the least a table edge extends to each side of a
  # docking location, since the box was slid under it there.
  edge_half_extent_m: 0.381
  # Guards against runaway confidence. Tempering: no location gains or loses more than this
  # many nats per second (a straight run at full speed gives at most 0.8 m/s * 3 = 2.4).
  max_evidence_nats_per_s: 4.0
  # Floor: no location (and no structure) falls more than e^4 = 55 times below the best, so
  # a change of mind never has more than 4 nats per level to overcome.
  max_log_odds: 4.0
  # Forgetting (modelling choices): with the stick released the belief relaxes to its prior
  # with a 4 s time constant (back to uniform within about 15 s: a pause is not forgotten
  # at once, a walk-away is); while driving, old evidence fades with 6 s.
  tau_idle_s: 4.0
  tau_input_s: 6.0
  # Uniform over locations (each perceived place equally likely), or over structures.
  prior: locations
  # Commitment: the top location needs probability 0.5 and a 0.25 lead over the second, both
  # held for 1 s; switching needs a 0.35 lead held for 0.3 s (hysteresis). Released after the
  # belief has been within 0.05 of the prior everywhere for 2 s. The thresholds are modelling
  # choices, checked in tests/assist/test_intent.py (no flip-flop under alternating input, a
  # change of mind followed). The commit dwell is measured: without it 31 % of episodes
  # committed, for about 2 s, to a wrong location before arrival (mostly the neighbouring
  # side round a table corner, before the final turn shows which side); with 1 s, 10 %.
  commit_prob: 0.5
  commit_margin: 0.25
  commit_dwell_s: 1.0
  switch_margin: 0.45
  switch_dwell_s: 0.5
  release_margin: 0.05
  release_dwell_s: 2.0
  # Carry-over between perception frames: the same location if it moved at most 0.3 m and its
  # heading at most 20 deg (the design's scoring tolerance is 0.10 m and 10 deg; re-perception
  # from a moving chair drifts by more).
  match_distance_m: 0.30
  match_heading_deg: 20.0

shared_control:
  # Policy blending (Dragan & Srinivasa 2013): u = (1 - alpha) u_user + alpha u_robot.
  # `confirm` waits for a held forward push before blending; `off` is the unassisted baseline.
  mode: blend
  # The robot never takes more than 70 %: the user's command always moves the chair
  # (modelling choice, the "aggressive but not autonomous" end of Dragan & Srinivasa's range).
  alpha_max: 0.7
  # Confidence (posterior of the committed location) at which assistance starts and peaks:
  # none at or below 0.6, full at 0.9 (modelling choice; uniform beliefs give 0).
  confidence_low: 0.6
  confidence_high: 0.9
  # Confirmation: a forward push of at least half deflection held for 1 s.
  confirm_forward: 0.5
  confirm_hold_s: 1.0
  # Cancel at once when the user pushes at least half-way in a direction more than ~100 deg
  # from the robot's command (cosine below -0.2) in the normalised command space.
  cancel_cosine: -0.2
  cancel_deflection: 0.5
  # After a cancel, blending resumes once the user has agreed with the robot (cosine 0.8,
  # within ~37 deg) for 1 s, or when the belief commits to another location.
  resume_cosine: 0.8
  resume_hold_s: 1.0
