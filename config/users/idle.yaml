# A user who never touches the joystick: the belief must stay at its prior and the chair must
# not move (the user always has the last word, and no input means stop).
kind: none
description: gives no input at all
