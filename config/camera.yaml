# Kinect v1 depth camera (datasheet: 640 x 480, 57 x 43 deg, 0.8 to 4.0 m) on a mast.
width_px: 640
height_px: 480
hfov_deg: 57.0
vfov_deg: 43.0
min_range_m: 0.8
max_range_m: 4.0
near_clip_m: 0.1
far_clip_m: 10.0
# Mount in the wheelchair base frame: 1.30 m above the floor as in the paper, behind the seat.
# Pitched 30 deg down, the 43 deg vertical field sees the floor from 1.0 m ahead and a 0.74 m
# table top from 0.45 m to 3.7 m ahead of the lens.
mount_x_m: -0.30
mount_y_m: 0.0
mount_z_m: 1.30
pitch_deg: 30.0
roll_deg: 0.0
yaw_deg: 0.0
# Axial noise sigma_z = k z^2 (Khoshelham & Elberink 2012): 1.4 mm at 1 m, 35 mm at 5 m.
noise: true
noise_coeff_per_m: 1.4e-3
# Depth from disparity d = f b / z, quantised to 1/8 px: steps of z^2 / (8 f b), 7.2 cm at 5 m.
baseline_m: 0.075
focal_ir_px: 580.0
disparity_step_px: 0.125
grazing_max_deg: 80.0       # no return beyond this angle of incidence
lateral_noise_px: 0.0
