# Intent inference and shared control (assist/intent/belief.py, assist/intent/blend.py; field
# meanings in assist/intent/config.py and docs/users.md).
#
# Where a number below is a modelling choice, it says so. "Measured" means
# `dockassist experiment intent-sweep --layouts 150` (seed 0; docs/users.md): 150 random layouts
# (1-3 rectangular tables with 1-3 docking sides each, 2-10 docking locations, the chair starting
# 2.5-5 m away on the approach side of its target), the moderate user (noise 0.15, a 5 Hz tremor of
# 0.1, 0.5 s reaction) on a unicycle chair at 50 Hz, each layout driven straight and again with a
# change of mind 1 s after the commitment. With the values below: the target was on top of the
# belief when the user stopped in 99 % of episodes and committed in 73 % (mostly a neighbour on the
# same edge is as likely until the last metre); 2 % committed to another location on the way; the
# correct commitment came a median 5.5 s after the first input (most starts are 3-5 m out); a
# change of mind reached the top of the belief in a median 1.34 s and the commitment in 1.92 s
# (p90 6.7 s), 52 % of them within 2 s, all counted from the change instant, so including the
# user's 0.5 s reaction. Without the turn evidence (turn_toward_nats_per_s 0): 97 % / 66 %, 1 %,
# 5.2 s, 1.79 / 2.29 s (p90 7.4 s), 14 %. The values before this sweep (beta 3.0, smoothing 0.5 s, commit dwell
# 1 s, switch 0.45 for 0.5 s) gave 96 % / 65 % / 4 % / 5.7 s and a change of mind 2.22 s to the
# top, 3.78 s to the commitment, none within 2 s. Figures marked "earlier sweep" come from the
# first version of that sweep (the steer user with noise 0.1) and were not re-run.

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
  # metre of cost-to-go a command gains. Measured, with smoothing 0.3 s, a 0.3 switch margin held
  # 0.2 s and tau_input 3 s: 4.5 with a 1 s commit dwell committed wrongly in 5 % of episodes, with
  # 1.5 s in 1 % (change of mind committed in 2.17 / 2.16 s); 6.0 in 11 % and 4 % (2.26 / 2.06 s).
  # With the values below, 6.0 commits wrongly in 2 % and follows a change of mind in 2.11 s
  # (42 % within 2 s) against 1 % and 2.29 s at 4.5; but in the closed loop with perception
  # (`dockassist experiment intent`, seed 0) it committed wrongly 0.75 / 0.67 times per assisted
  # steady / moderate episode against 0.33 / 0.58 at 4.5 (0.17 / 0.42 at 3.0), mostly on
  # two_tables' round-table view, whose perceived locations jump 5-16 cm from frame to frame, and
  # inferred the moderate user's seat in 11 of 12 episodes (12 of 12 at 4.5). 4.5 is the choice
  # that keeps the loop's inference as it was at 3.0 and follows a change of mind about 1.5 s
  # sooner (the earlier sweep: 2.0 left 37 % uncommitted, 3.0 23 %).
  beta_per_m: 4.5
  # Low-pass (time constant) on the stick before it is read as evidence. Earlier sweep, noise
  # 0.25 and a 0.15 tremor: without it the intended location was on top at arrival in 69 % of
  # episodes, with 0.5 s in 96 %. Intent changes more slowly than a hand's jitter. Measured at beta 3.0
  # over 80 layouts: 0.3 s and 0.5 s both kept the target on top at arrival in 94 %, and 0.3 s
  # brought a change of mind to the top 0.1 s sooner (2.08 / 2.19 s).
  smoothing_s: 0.3
  # Look-ahead over which a command's effect on the cost is measured (the likelihood is then a
  # rate, independent of the sampling rate). Modelling choice: about one reaction time.
  horizon_s: 0.5
  # Default cost-to-go (assist/intent/geometry.py): distance to go along the cheapest route +
  # heading_weight_m * (1 - cos heading error); (1 - cos) is smooth at zero, so jitter about the
  # right heading is not evidence against the location aimed at. Earlier sweep: 0.5 committed
  # wrongly in 3 % of episodes but a 125 deg change of mind took 2.3 s to reach the top; 1.0 took
  # 1.5 s but committed wrongly in 18 %; 0.7 takes 1.8 s (tests/assist/test_intent.py) at 6 %.
  # Measured over 80 layouts (beta 3.0, the earlier commitment settings): 1.0 against 0.7 brings a change
  # of mind to the top in 1.78 s instead of 2.19 s, but the target is on top at arrival in 81 %
  # instead of 94 % and 12-15 % of episodes commit wrongly instead of 5 %.
  heading_weight_m: 0.7
  # Pure-pursuit carrot (modelling choice), and the offset from the approach line that counts
  # as plain distance (the chair's half width, 0.32 m); beyond it, and for any offset over the
  # last lookahead_m, each metre counts side_factor times, since joining the line from the side
  # takes a turn, a drive and a turn (modelling choice). Measured: with a hard corridor instead
  # (off the line meant back to the staging pose) the intended location was on top at arrival in
  # 79 % of episodes.
  lookahead_m: 0.5
  corridor_m: 0.3
  side_factor: 3.0
  # Offsets from the line are rounded off (quadratic) below the design's 0.10 m pose tolerance,
  # so a chair wobbling about its approach line is not moving away from it on average
  # (measured: 93 % on top at arrival without, 96 % with).
  smooth_m: 0.10
  # Routes around a table edge keep this clear of its ends: the chair's half width plus 3 cm.
  clearance_m: 0.35
  # Half the paper's box width (30 in): the least a table edge extends to each side of a
  # docking location, since the box was slid under it there.
  edge_half_extent_m: 0.381
  # Turn evidence, which does not wait for progress (off: 0). The stick's (low-passed) turn times
  # the turn toward each location, clip(turn_gain_per_rad * heading error), the error taken
  # turn_lag_s back along the current turn, at turn_toward_nats_per_s per unit, is added to the
  # location's rate before the cap, so a turn toward B raises B at once against A, lined up
  # straight ahead. Measured at 2.5 (lag 0.15 s), 150 layouts, moderate user, against it off (top /
  # committed at arrival, wrong, commit median, change of mind to top / commitment median, within
  # 2 s, kept): 99 / 73 % against 97 / 66 %, wrong 2 % against 1 %, commit 5.47 against 5.18 s,
  # change 1.34 / 1.92 s against 1.79 / 2.29 s, 52 % against 14 % within 2 s, kept 60 % against
  # 79 %. With the model's gain half or twice the simulated users' 1.5 per rad (0.75 / 3.0) the
  # change of mind still commits in 1.94 / 1.84 s, wrong 1 / 5 %. Steady and high users (100
  # layouts): change committed in 1.70 s against 2.13 s and 3.35 against 4.08 s, wrong 1 / 3 %
  # against 0 / 2 %, kept 90 / 51 % against 92 / 75 %. In the closed loop (`dockassist experiment
  # intent`, seed 0, 108 episodes, frames matched as a whole, the location memory before it kept
  # places seen free) against 0: a change of mind committed
  # a median 1.7 s after the change with assistance (10 of 16 within 2 s) against 3.1 s (4 of 16);
  # the moderate user's seat inferred in 12 of 12 against 11 of 12, wrong 0.25 against 0.42 per
  # assisted episode; the steady user wrong 0.50 either way; the assisted change of mind docked in
  # 56 % against 67 %. (A closed loop on older code with one change-of-mind episode per scene,
  # 5 episodes, had found it slower; superseded by this run.)
  # Tried and dropped: a second term penalising the misfit
  # (turn - clip(gain * error))^2 committed sooner but wrongly in 6-12 % of episodes, and made the
  # alternating-ambiguous-input test switch once.
  turn_toward_nats_per_s: 2.5
  turn_gain_per_rad: 1.5      # the steering users' (assist/users/scripted.py, every config/users/ file)
  turn_lag_s: 0.15
  # Guards against runaway confidence. Tempering: no location gains or loses more than this
  # many nats per second (a straight run at full speed gives 0.8 m/s * 4.5 = 3.6).
  max_evidence_nats_per_s: 4.0
  # Floor: no location (and no structure) falls more than e^4 = 55 times below the best, so a
  # change of mind never has more than 4 nats per level to overcome (modelling choice).
  max_log_odds: 4.0
  # Forgetting (modelling choices): with the stick released the belief relaxes to its prior
  # with a 4 s time constant (back to uniform within about 15 s: a pause is not forgotten at
  # once, a walk-away is); while driving, old evidence fades with 6 s.
  tau_idle_s: 4.0
  tau_input_s: 6.0
  # Uniform over locations (each perceived place equally likely), or over structures.
  prior: locations
  # Commitment: the top location needs probability 0.5 and a 0.25 lead over the second, both
  # held for 1.5 s; switching needs a 0.40 lead held for 0.2 s (hysteresis). Released after the
  # belief has been within 0.05 of the prior everywhere for 2 s. The commit dwell is measured:
  # the earlier sweep found that without one 19 % of episodes committed, for about 2 s, to a wrong
  # location before arrival (mostly the neighbouring side round a table corner, before the last
  # turn shows which side); with tau_input 3 s and a 0.3 switch margin, 1 s gives 5 % and 1.5 s 1 % at
  # beta 4.5 (11 % and 4 % at beta 6.0); with the values below, 1 %. Switching: measured at beta 3.0, a 0.45 lead held 0.5 s took 3.78 s to commit a change
  # of mind, 0.2 s 3.48 s, a 0.3 lead for 0.2 s 2.96 s; at beta 4.5 and 6.0, 0.30 and 0.37 for
  # 0.2 s differ by 0.05 s or less. 0.40 is the least margin with which tests/assist/test_intent.py's
  # wiggle (input reversed whenever the lead reaches +-0.29; with the smoothing the lead overshoots
  # to +-0.35 at beta 4.5, +-0.38 at 6.0) commits once and never flips; at 0.37 and beta 6.0 it
  # switched once. A 0.35 margin held 0.3 s
  # flipped 12 times in 40 s at beta 3.0 (earlier sweep).
  commit_prob: 0.5
  commit_margin: 0.25
  commit_dwell_s: 1.5
  switch_margin: 0.40
  switch_dwell_s: 0.2
  release_margin: 0.05
  release_dwell_s: 2.0
  # Carry-over between perception frames: the same location if it moved at most 0.3 m and its
  # heading at most 20 deg (the design's scoring tolerance is 0.10 m and 10 deg; re-perception
  # from a moving chair drifts by more).
  match_distance_m: 0.30
  match_heading_deg: 20.0
  # Along its table edge a location may be allowed to slide further: perception spreads its boxes
  # evenly over the part of a free edge it sees, and as the chair nears a long edge that part
  # shrinks, so the boxes slide (workbench: 0.37-0.51 m between frames 0.5 s apart, places 0.99 m
  # apart). The frames are matched as a whole (common/assignment.py), so a row that slides keeps
  # its order. Measured in the closed loop (seed 0): one box width (0.762) let workbench's change
  # of mind keep its commitment through a slide (commitment 2.1 s after the change instead of
  # 3.4 s, 2 seeds, turn evidence off), but the moderate user's seat there went to its neighbour
  # when the row did not slide as one (kept at 0.30), so the gate along the edge is the plain one.
  match_along_edge_m: 0.30

shared_control:
  # Policy blending (Dragan & Srinivasa 2013): u = (1 - alpha) u_user + alpha u_robot.
  # `confirm` waits for a held forward push before blending; `off` is the unassisted baseline.
  mode: blend
  # The robot never takes more than 70 %: the user's command always moves the chair
  # (modelling choice: on the aggressive side of Dragan & Srinivasa's timid-to-aggressive
  # arbitration, without handing over entirely).
  alpha_max: 0.7
  # Confidence (posterior of the committed location) at which assistance starts and peaks:
  # none at or below 0.6, full at 0.9 (modelling choice; uniform beliefs give 0).
  confidence_low: 0.6
  confidence_high: 0.9
  # Confirmation: a forward push of at least half deflection held for 1 s.
  confirm_forward: 0.5
  confirm_hold_s: 1.0
  # Cancel at once when the user pushes at least half-way in a direction more than 120 deg from
  # the robot's command (cosine below -0.5) in the normalised command space; blending resumes
  # once the user's command is back within 60 deg of the robot's (cosine 0.5) for 0.5 s, or when
  # the belief commits to another location. Measured with assist/shared_control/loop.py (steer user,
  # seed 1, 8 episodes on 6 scenes): a forward push with no consent rule cancelled on the plan's
  # first reverse segment; with it, a -0.2 cancel (100 deg) still cancelled on a re-plan's
  # sudden turn and 4 docked; with -0.5 and resuming at 0.5, 5 docked (the other three end in
  # a collision or a timeout under either setting).
  # Pause (no blend for that step) when the push is as strong but more than 90 deg off the robot's
  # command: a user turning toward another place after a change of mind is not held to the old
  # course by the robot's 70 % share (modelling choice; the issue asks that strong input against
  # the assistance pause or cancel it at once).
  pause_cosine: 0.0
  forward_is_consent: true
  cancel_cosine: -0.5
  cancel_deflection: 0.5
  resume_cosine: 0.5
  resume_hold_s: 0.5
