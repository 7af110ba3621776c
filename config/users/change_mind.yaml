# A driver who changes their mind: heads for candidate 0, then from t = 5 s for candidate 1.
kind: steer
description: heads for candidate 0, switches to candidate 1 at 5 s
target: {index: 0}
changes:
  - {at_s: 5.0, target: {index: 1}}
noise_std: 0.05
# Stopped misaligned (beyond 3 cm or 2 deg of the approach line), the user backs out 0.6 m and
# tries again, twice at most (modelling choice: a user who means to dock properly, not forever).
retries: 2
