# Range sensors round the wheelchair's base (common/range_sensor_config.py, sim/range_sensors.py,
# assist/docking/range_sensing.py). The mast camera sees neither what is behind the chair nor what
# stands low just in front of the footrest, behind the user's legs. Powered-wheelchair
# collision-avoidance kits put ultrasonic and infrared time-of-flight sensors round the frame for
# that (LUCI); one time-of-flight part is modelled here, at every mount.
#
# ST VL53L1X, a 940 nm SPAD time-of-flight ranger (datasheet DS12385, user manual UM2356), run in
# long distance mode with a 100 ms timing budget: the conditions of the datasheet's dark-room
# performance table (Table 6: targets filling the field of view, detection rate 100 %).
model:
  name: ST VL53L1X
  # UM2356: "the minimum ranging distance is 40 mm; under this distance the sensor will detect a
  # target but the measurement will not be accurate". A closer target reads as 40 mm.
  min_range_m: 0.04
  # Table 6, white 88 % target, dark, typical: 360 cm (400 cm needs a 140 ms budget). Echoes are
  # reported out to here; farther is no echo.
  max_range_m: 3.6
  # How far a no-echo reading vouches for free space: Table 6's guaranteed (minimum) range for a
  # dark grey 17 % target, 80 cm. A darker or thinner target than that can go unseen beyond it,
  # so neither the map nor the speed limit trusts "no echo" farther.
  free_range_m: 0.8
  # Table 1 / section 3.1: receiver field of view 27 degrees typical (diagonal, full 16 x 16 SPAD
  # ROI), modelled as a circular cone of half that. The square array's sides see about 19 degrees,
  # so on its horizontal and vertical axes the model's cone is a little wider than the part's.
  half_angle_deg: 13.5
  # UM2356: the inter-measurement period must exceed the timing budget plus 4 ms: 100 ms + 4 ms,
  # rounded up to 105 ms, so 9.5 measurements a second.
  rate_hz: 9.5
  # Table 6: ranging error +/- 20 mm typical in the dark ("the sum of the accuracy and the
  # repeatability error", UM2356), read as a 2-sigma band; the datasheet gives one band for the
  # whole range, so nothing grows with distance.
  sigma_m: 0.010
  sigma_per_m: 0.0
  # The range is reported in whole millimetres.
  resolution_m: 0.001
  # ST states its range tables at a detection rate: 100 % in the VL53L1X's dark-room table, at
  # least 94 % in its predecessor VL53L0X's (DS "max ranging capabilities"). Daylight and targets
  # that fill only part of the cone lower it. We take the 94 % floor: one reading in 17 reports
  # range status 2 ("signal fail", no target) although something is in range.
  dropout_probability: 0.06
  # The cone in the simulator: its axis and two rings of 8 rays (at 6.75 and 13.5 degrees). Rays
  # on the outer ring are 10 degrees apart, 18 cm at 1 m, so a 5 cm leg can fall between them
  # (the real part integrates the whole cone).
  rings: 2
  rays_per_ring: 8
# Mounts in the base frame (drive-axle midpoint on the floor; config/wheelchair.yaml). Each axis
# is tilted up by the half-angle, so the cone's lower edge runs level at the mount's height and the
# floor is never in view (one range cannot tell the floor from an obstacle; the config loader
# refuses a cone that meets the floor within max_range_m). The sensors sit low, 12 cm up on the
# base box (which spans 8-40 cm), so they see anything taller than that; the top of the cone
# reaches 0.57 m at 1 m, the knee height of config/planner.yaml at 1.2 m.
sensors:
  # On the footrest's front corners (x 0.55, half-width 0.20, 6-16 cm up), toed in 10 degrees:
  # the two cones cross the centre line 0.46 m ahead (0.20 m / tan 23.5 deg).
  - {name: front_left,  x_m: 0.55, y_m: 0.20,  z_m: 0.11, yaw_deg: -10.0, pitch_deg: 13.5}
  - {name: front_right, x_m: 0.55, y_m: -0.20, z_m: 0.11, yaw_deg: 10.0,  pitch_deg: 13.5}
  # On the base box's sides (half-width 0.30) behind the drive wheels (radius 0.17 about x = 0).
  - {name: side_left,   x_m: -0.30, y_m: 0.30,  z_m: 0.12, yaw_deg: 90.0,  pitch_deg: 13.5}
  - {name: side_right,  x_m: -0.30, y_m: -0.30, z_m: 0.12, yaw_deg: -90.0, pitch_deg: 13.5}
  # Three on the base box's back (x -0.50), looking straight back, 0.25 m apart: the cones meet
  # 0.52 m behind them (0.125 m / tan 13.5 deg) and the outer ones reach the footprint's 0.32 m
  # half-width 0.29 m behind them.
  - {name: rear_left,   x_m: -0.50, y_m: 0.25,  z_m: 0.12, yaw_deg: 180.0, pitch_deg: 13.5}
  - {name: rear_centre, x_m: -0.50, y_m: 0.0,   z_m: 0.12, yaw_deg: 180.0, pitch_deg: 13.5}
  - {name: rear_right,  x_m: -0.50, y_m: -0.25, z_m: 0.12, yaw_deg: 180.0, pitch_deg: 13.5}
