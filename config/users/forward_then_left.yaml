# Open-loop joystick script: times in seconds from the start of the episode; forward and turn are
# deflections in [-1, 1] (turn > 0 is to the left). Between and after segments the stick is released.
kind: segments
description: drives straight, pauses, then arcs to the left
segments:
  - {t0_s: 0.5, t1_s: 3.0, forward: 0.6, turn: 0.0}
  - {t0_s: 4.0, t1_s: 7.0, forward: 0.5, turn: 0.4}
