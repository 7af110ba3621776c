# A steady driver who heads for the first docking candidate perception lists.
kind: steer
description: steers at candidate 0 with a little noise and an ordinary reaction time
target: {index: 0}
noise_std: 0.05             # small unsteadiness of a practised hand (modelling choice)
reaction_delay_s: 0.3       # a typical simple visual reaction time is 0.2-0.3 s
# Stopped misaligned (beyond 3 cm or 2 deg of the approach line), the user backs out 0.6 m and
# tries again, twice at most (modelling choice: a user who means to dock properly, not forever).
retries: 2
