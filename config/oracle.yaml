# Ground-truth oracle: the exact-geometry reference that perception is scored against
# (sim/oracle.py; field-by-field notes in docs/scenes.md, "Ground truth").
#
# The knee-space box of Jain & Argall, "Automated Perception of Safe Docking Locations with
# Alignment Information for Assistive Wheelchairs", Sec. III-E: 26 x 30 x 19 in (h x w x d),
# sized from the ADA 2010 Standards' knee clearance (306.3: 27 in high at the front, 30 in
# wide, 19 in deep at most; the paper uses 26 in of height).
box_height_m: 0.6604        # 26 in
box_width_m: 0.762          # 30 in, along the edge
box_depth_m: 0.4826         # 19 in, from the edge inward
# Free intervals are found by sweeping the box centre along each edge (or the arc length of a
# round boundary) at this step and bisecting every free/blocked transition down to `refine_tol_m`.
# Any blocked stretch is at least one box width (0.76 m) long, so the 5 mm sweep never misses
# one; reported interval ends lie on the free side, within 1 mm of the exact end.
sweep_step_m: 0.005
refine_tol_m: 0.001
# ADA 305.3 clear floor space, 30 x 48 in, for a forward approach on the seat's centre line,
# in front of the edge; it must be free of solids below the 27 in knee clearance (ADA 306.3.1).
clear_floor_width_m: 0.762
clear_floor_depth_m: 1.219
clear_floor_height_m: 0.686
# Visibility: a regular grid of sample points inside each seat's box (along the edge, inward,
# up), projected into a noise-free depth image. A sample counts as observed when the rendered
# depth on its pixel is no nearer than the sample's own depth minus this tolerance: 2 cm covers
# the difference between the sample's ray and its pixel's ray on a floor seen at 30 to 50 deg
# (12 mm per pixel at 3 m on 640 x 480) and the depth buffer's resolution.
visibility_samples: [12, 8, 8]
visibility_depth_tolerance_m: 0.02
