# A driver with a hand tremor: a sinusoid on both axes at a Parkinsonian rest-tremor frequency
# (4-6 Hz; essential tremor spans 4-12 Hz), plus larger noise and a slower reaction.
kind: steer
description: steers at candidate 0 with a 5 Hz tremor
target: {index: 0}
noise_std: 0.1
tremor_amplitude: 0.2       # a fifth of full deflection: a clearly visible tremor (modelling choice)
tremor_frequency_hz: 5.0
reaction_delay_s: 0.5
# Stopped misaligned (beyond 3 cm or 2 deg of the approach line), the user backs out 0.6 m and
# tries again, twice at most (modelling choice: a user who means to dock properly, not forever).
retries: 2
