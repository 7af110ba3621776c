# A driver who gives input in bursts (fatigue, attention elsewhere): on 60 % of the time, in
# random on/off stretches whose mean cycle is 4 s.
kind: steer
description: steers at candidate 0 in bursts, 60 % of the time
target: {index: 0}
noise_std: 0.05
duty: 0.6
input_period_s: 4.0
# Stopped misaligned (beyond 3 cm or 2 deg of the approach line), the user backs out 0.6 m and
# tries again, twice at most (modelling choice: a user who means to dock properly, not forever).
retries: 2
