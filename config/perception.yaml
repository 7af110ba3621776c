# Perception: the paper's algorithm (Jain & Argall, "Automated Perception of Safe Docking
# Locations with Alignment Information for Assistive Wheelchairs", Sec. III) with its numbers.
# Point counts are at the Kinect's 640 x 480 and scale with the cloud:
#   eta_eff = eta * (pixels / 307200) * (working points / pixels)
# (pixels = H * W of an organised cloud, or rows of an unorganised one).

# --- III-A candidate docking structures --------------------------------------------------------
# vertical_histogram: height histogram in the gravity-aligned frame (default; no random sampling,
# the paper names its RANSAC plane fits as the main source of errors). ransac: the paper's
# repeated RANSAC planes (open3d segment_plane), kept when perpendicular to the vertical.
surface_method: vertical_histogram
min_height_m: 0.7112        # tau = 28 in (paper III-A)
max_height_m: 1.22          # ADA 308.2.1: 48 in maximum forward reach; higher is no work surface
min_points: 3000            # eta = 3000 points at 640 x 480 (paper III-A)
max_tilt_deg: 5.0           # "perpendicular to the vertical": a level top plus the pose error of a
                            # mast camera (a few degrees of pitch from a floor fit or a wobbling mast)
# Height tolerance at range r: height_tol_m + height_tol_per_m2 * r^2. The Kinect's axial error
# is sigma = 1.4e-3 r^2 (Khoshelham & Elberink 2012) and its disparity steps r^2 / (8 f b)
# = 2.87e-3 r^2 (f = 580 px, b = 0.075 m): 3 sigma + half a step = 5.6e-3 r^2. The constant is
# the near-range floor of 1.5 cm (2-3 quantisation steps at 1-1.5 m plus the plane's flatness).
height_tol_m: 0.015
height_tol_per_m2: 0.0056
histogram_bin_m: 0.01       # finer than the tolerance at the closest range (1.5 cm)
# Organised clouds: a point belongs to a horizontal surface only if the normal of the surface through
# it and the points 8 image rows and columns away (at 480 rows) is within 10 deg of vertical. Measured
# on simulated Kinect frames (noise on): range noise runs along the rays, nearly level for tops seen
# at 2-3 m, so their normals stay within a few degrees; walls, seen at any angle, are near 90 deg.
slope_probe_px: 8
max_slope_deg: 10.0
# Tops are only measured out to 3.5 m: the paper found its method reliable to about 3 m, and beyond
# 3.5 m the Kinect's depth steps (3.5 cm there, 4.6 cm at 4 m) make a wall's points look locally level.
# An edge farther than this is never confirmed, like one cut by the image border.
max_surface_range_m: 3.5
working_points: 80000       # a 640 x 480 frame is strided by 2 (76800 points): the 16-33 ms budget
min_valid_points: 100       # fewer finite points than this is no depth frame
# Euclidean clustering on a grid (paper: "each planar patch is clustered"). The gap bridges the
# spacing of strided points on a top seen at 3 m (the paper's working range): 2 px x 3 m / 580 px
# / sin(10 deg) = 6 cm; two tables closer than 9 cm are one docking surface anyway.
cluster_cell_m: 0.03
cluster_gap_m: 0.09
ransac_voxel_m: 0.03        # deps.md: voxelise before open3d's segment_plane
ransac_distance_m: 0.02     # inlier distance of a plane: the tolerance at 1.5 m (0.015 + 0.0056*1.5^2)
ransac_iterations: 500      # segment_plane stops early at its 0.99999999 probability (deps.md)
ransac_max_planes: 8        # floor, walls, a few tops

# --- Floor (when the cloud comes without a camera pose) ----------------------------------------
floor_max_angle_deg: 60.0   # floor normal within this of the camera's up (-y): cameras pitched up to 60 deg
floor_below_margin_m: 0.05  # the floor is the lowest surface: points this far below it (or the range
floor_max_below_fraction: 0.02  # tolerance, if larger) may be at most 2 % of the cloud (noise, reflections)
floor_min_points: 3000      # as eta: a floor patch at least as large as a table top

# --- III-B shape ----------------------------------------------------------------------------------
shape_grid_px: 200          # hull raster: 200 px across whatever its size (0.5 cm at 1 m)
circle_tol_frac: 0.04       # hull points within 4 % of the radius (or 1.5 cm) lie on the circle:
circle_tol_m: 0.015         # the hull of noisy points at 3 m deviates by about 2 sigma = 2.5 cm on r = 0.6 m
circle_min_outline_fraction: 0.6  # a whole top seen: the outline follows the circle almost all round;
circle_min_arc_deg: 150.0         # a rectangle's outline touches its circumcircle only near the corners (< 10 %)
circle_ransac_iterations: 200     # triples: with half the outline on the circle, 200 draws miss with p < 1e-12
# III-D refined (perception/rim_fit.py): the circle is refitted to the hull vertices where rays show the
# real rim (probed outward every 1 cm, two Kinect pixels at 3 m, out to edge_probe_m; straight edges are
# probed the same way), the other vertices
# being lower bounds. At least 60 deg of rim evidence (a centre shifted toward the camera with a smaller
# radius fits a short near arc as well; the lower bounds hold it from 60 deg on). Measured on the 4
# simulated round-table views x 10 noisy frames (round_table_2_objects_3_chairs, round_table_3_chairs,
# round_table_legs, two_tables "round"): far-rim error -4.3..-0.3 cm for the whole-hull fit (mean
# -2.1), -1.5..+1.3 cm refitted (mean 0.0); radius -0.6..+0.7 cm, centre within 0.9 cm.
rim_probe_step_m: 0.01
# Past an outline facing away from the camera a missing return proves the top ended only where the
# sensor would have seen the top: Kinect v1 returns thin out from about 75 deg from the normal.
rim_no_return_max_deg: 75.0
rim_min_arc_deg: 60.0

# --- III-C corners and edges -------------------------------------------------------------------
corner_method: min_area_rect  # Table I: minimum-area rectangle (faster and fewer spurious corners) or hough_lines
rect_trim_fraction: 0.002   # quantile trimmed off each side: 2.4 mm on a 1.2 m top, drops stray returns
grid_cell_m: 0.02           # Hough-lines grid (3x3 morphology on it, as the paper)
edge_step_m: 0.025          # lambda step of Eq. (1): the box slides in 2.5 cm strips
# An edge is confirmed where the top was seen 8 cm inside it (> 2 strided pixels at 3 m) and the rays
# show it ended just outside: probes step out every rim_probe_step_m up to 8 cm at the top's height;
# while a probe measures a surface at its own depth (within the range tolerance: the top, its edge
# face, or a wall or backrest standing against it) the walk goes on; the first that does not decides:
# the ray went on past it (confirmed), something nearer hides it (not confirmed: most often a pushed-in
# chair's backrest, whose seat stands in the knee space), no return (below).
edge_probe_m: 0.08
# A pixel with no return beyond an edge shows the top ended only where a top would have returned:
# depth sensors lose horizontal surfaces at grazing incidence, so beyond this angle from the normal
# "no return" proves nothing. 80 deg is where the simulated Kinect stops returning (config/camera.yaml
# grazing_max_deg); a real Kinect v1's returns thin out from about 75 deg, the safer value for real clouds.
# Beyond it the edge is unseeable (unknown, not "no edge"): on a straight edge confirmed over at
# least one box width it still carries locations, the edge's line running on through it.
edge_max_incidence_deg: 80.0
# Beyond where the top itself is seen, its front face (looking at the camera) still shows the edge:
# points within 3 cm of the edge's line, 1 to 6 cm below the top (tops are 18-50 mm thick), with
# no gap over 5 cm (two sweep steps), extend a straight edge past the rectangle fitted to the top.
face_depth_m: 0.06
face_min_below_m: 0.01
face_band_m: 0.03
face_max_gap_m: 0.05

# --- III-E safe locations (ADA knee and toe clearance box) ---------------------------------------
box_height_m: 0.6604        # 26 in (paper III-E, from ADA 306)
box_width_m: 0.762          # 30 in
box_depth_m: 0.4826         # 19 in
box_floor_margin_m: 0.03    # the floor is not an obstacle: ignore points within 3 cm (or the range tolerance) of it
# The box is tested 1 cm larger to the sides and inward, for the error of the free stretch's ends.
# Measured with no margin on the 12 shipped scenes, every viewpoint, 10 noisy frames each (290 frames),
# against the oracle's free intervals: straight edges' ends reach past the true ones by p95 0.0 cm,
# at most 2.3 cm where the obstacle is seen (20 more ends, 10-20 cm, lie where a chair pushed in
# under the top is hidden); round edges' by p95 2.1-3.9 cm (range noise smears a leg or a chair
# along the rays). Seats spread with equal gaps seldom sit at an end: boxes touching something in
# the true geometry were 9 with no margin, 4 at 0.5 cm, 1 at 0.75 cm, none from 1.0 cm on.
box_margin_m: 0.01
box_max_points: 20          # at 640 x 480: a 5 cm leg at 3 m shows 1000+ px, noise a handful
corner_clearance_m: 0.0     # the box stays within the edge; the corner itself is excluded by that
# A location needs 80 % of the edge under its box confirmed as a seen edge, or unseeable (beyond the
# grazing limit) on a straight edge confirmed over at least a box width. Measured with the unseeable
# stretches over the 12 shipped scenes, every viewpoint, 10 noisy frames (290 frames): 5 more true
# positives (table_4_chairs at 45 deg: 78 % of the back seat's edge confirmed, the rest beyond 80 deg),
# no new false positive; counting stretches hidden behind something as well put a box over a pushed-in
# chair's hidden seat, behind its backrest, in all 10 frames of table_4_chairs at -45 deg: they do not count.
min_edge_support: 0.8
# Free stretches are searched with the box centre every 5 mm (the ground-truth oracle's sweep step; the
# strips of Eq. (1) stay at edge_step_m): a free stretch a few centimetres long between two legs shows,
# and its ends are known to 5 mm.
sweep_step_m: 0.005

# --- Object anchoring (III-E.2) --------------------------------------------------------------------
object_min_above_m: 0.02    # Gamma: 2 cm ...
object_max_above_m: 0.15    # ... to 15 cm above the surface (paper III-E.2)
object_min_points: 150      # at 640 x 480: a 9 cm mug at 2.5 m covers about 300 px
object_cell_m: 0.01
object_gap_m: 0.03          # objects on one table stand further apart than 3 cm
object_min_radius_m: 0.025  # espresso cup
object_max_radius_m: 0.2    # large dinner plate / serving bowl

# --- Beyond the paper: observation, confidence, clear floor space ---------------------------------
box_samples_depth: 5        # box volume sampled every 10 cm (9 x 5 x 6 samples)
box_samples_height: 6
free_min_observed_fraction: 0.3   # "free" needs rays through 30 % of the box: under the far edge of a
                                  # table the camera sees only below the near edge's line of sight
depth_block_px: 2           # depth image reduced by the nearest of 2 x 2 pixels (conservative)
plane_rms_scale_m: 0.02     # plane quality 1/2 at 2 cm rms (the Kinect's 3 sigma at 2 m)
floor_space_length_m: 1.219 # ADA 305.3 clear floor space 48 in ...
floor_space_width_m: 0.762  # ... by 30 in
floor_clear_min_height_m: 0.05   # a threshold strip or cable is no obstacle
# Up to the top of the seated user: the tallest body part in config/wheelchair.yaml (torso, 1.35 m) plus
# 15 cm for posture and depth noise (the planner's head_height_m, 1.50 m). A wall 5 cm behind a desk's
# back edge stands above the knee height only; the chair's torso would still hit it.
floor_clear_head_margin_m: 0.15
floor_clear_max_points: 20
floor_clear_min_observed: 0.5
# A location whose clear floor space is seen blocked (the chair cannot stand in front of it):
# "keep" reports it with floor_clear false and confidence 0 (the ground truth scores the box alone,
# assist/evaluation/scoring.py; the closed loop drives only to locations not seen blocked); "keep_free" (default)
# does so when what the camera saw of its knee space speaks for it: the box was seen free (status
# free), or more of it was seen empty than lies hidden behind something standing beneath the top
# (hidden_fraction < observed_fraction; the top's own shadow counts for neither). It drops the rest,
# saying so in the refusals (code floor_space_blocked): the floor speaks against them, what hid them
# may fill them, and no chair can approach to look. Measured with `dockassist experiment
# perception-scenes` (the 12 shipped scenes, every viewpoint, 10 noisy frames: 290 frames, seed 0):
# "drop" 457 true positives, 0 false positives; "keep" 490 and
# 19, all unobserved boxes (2-16 % seen) under the back edge of a desk against a wall, in the shadow of
# its drawer pedestal (hidden 40-60 % of the box) and blocked by it and the modesty panel; "keep_free"
# 490 and 0: the unobserved true positives it keeps (13) are round-table seats 23-25 % seen, 4-20 % hidden.
floor_blocked: keep_free
