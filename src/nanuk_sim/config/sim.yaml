# nanuk_sim sim_node parameters (load into the node's private namespace). Units in every comment.
terrain: pits               # flat|pits|slopes|rugged|mixed|file:/abs/path.tif|bundle:/abs/bundle_dir
seed: 0                     # terrain and LiDAR-noise seed (integer)
course_length_m: 40.0       # procedural: goal at (course_length_m, 0) m; bundle: length of path cropped, m
course_width_m: 24.0        # lateral extent of procedural terrains / width of a bundle crop, m
terrain_resolution_m: 0.1   # heightfield cell size, m
hazard_density: 0.5         # hazards per 100 m^2 besides those on the start-goal line (1/100 m^2)
on_line_hazards: 3          # hazards centred on the start-goal line (count)
clear_radius_m: 3.5         # no hazard within this distance of the start and the goal, m
# start_x: 0.0              # start pose in map, m, m, rad (default: the terrain's own start)
# start_y: 0.0
# start_yaw: 0.0
# goal_x: 40.0              # goal in map, m (default: the terrain's own goal)
# goal_y: 0.0
goal_tolerance_m: 1.0       # GOAL_REACHED within this horizontal distance, m
real_time_factor: 1.0       # sim seconds per wall second; 0 = as fast as possible
sync:                       # lock-step with the stack (nanuk_sim/lockstep.py); sim_stack.launch sets topics
  topics: []                # stamped topics (Header first) the simulator waits for; empty: no lock-step
  margin_s: 0.02            # never step further than a topic's newest stamp + its period + this, s (sim)
  initial_period_s: 0.1     # a topic's period until two stamps are heard (then: longest recent interval), s (sim)
  max_period_s: 1.0         # longer stamp intervals count as this, s (sim)
  period_window: 8          # recent stamp intervals the period is the longest of (count)
  timeout_s: 2.0            # a topic silent this long is dropped until it publishes again, s (wall)
  startup_timeout_s: 60.0   # hold the start this long for a publisher on every topic, s (wall)
lidar_worker: true          # cast LiDAR scans in a worker process, overlapping physics (bool; false: in the node)
physics_rate_hz: 100.0      # fixed physics step rate, Hz
solver_iterations: 20       # Bullet solver iterations per step (count)
clock_rate_hz: 100.0        # /clock publications per sim second, Hz
odom_rate_hz: 50.0          # odom, ground_truth/odom and TF odom->base_link rate, Hz (sim time)
cmd_timeout_s: 0.5          # hold the last cmd_vel this long, then zero, s (sim time)
stuck_time_s: 5.0           # STUCK after this long without progress while commanded to move, s
stuck_distance_m: 0.2       # progress = moving more than this, m ...
stuck_yaw_rad: 0.35         # ... or turning more than this, rad
tip_over_deg: 60.0          # TIPPED_OVER when body z is this far from vertical, deg
event_rate_hz: 20.0         # hazard / stuck / goal checks per sim second, Hz
terrain_cloud_step_m: 0.3   # spacing of the latched terrain_cloud for RViz, m
map_frame: map
odom_frame: odom
base_frame: base_link
lidar_frame: lidar
hazard:                     # ground truth thresholds (also used to derive hazards of a GeoTIFF without band 2)
  depth_m: 0.15             # pit: this far below the surrounding ground, m
  height_m: 0.25            # bump: this far above the surrounding ground, m
  slope_deg: 25.0           # too steep above this local slope, deg
  smooth_window_m: 4.0      # median window giving the surrounding ground (GeoTIFF without band 2), m
  slope_smooth_m: 0.2       # Gaussian sigma before the slope, m
bundle:                     # terrain: bundle:DIR
  offset_m: 0.0             # the course starts this far along the path, m
  path_csv: ""              # path CSV (x_m, y_m in map metres); empty = DIR/path.csv or DIR/../path/path.csv
  roughness_m: 0.02         # std of fine roughness added to the upsampled DEM, m
  dem_slope_hazard: true    # mark upsampled DEM steeper than hazard/slope_deg as hazard (bool)
lidar:
  channels: 16              # beams (count), ring 0 = lowest
  min_elevation_deg: -15.0  # lowest beam, deg
  max_elevation_deg: 15.0   # highest beam, deg
  horizontal_resolution_deg: 0.4   # azimuth step, deg
  rate_hz: 10.0             # scans per sim second, Hz
  min_range_m: 0.4          # m
  max_range_m: 100.0        # m
  range_noise_std_m: 0.02   # Gaussian range noise (1 sigma), m
  mount_x_m: 0.2            # mount position in base_link, m
  mount_y_m: 0.0            # m
  mount_z_m: 0.5            # m
  mount_roll_rad: 0.0       # mount orientation in base_link, rad
  mount_pitch_rad: 0.0      # rad
  mount_yaw_rad: 0.0        # rad
  num_threads: 1            # rayTestBatch threads (0 = Bullet decides, 1 = single core: measured faster on 2 busy cores)
vehicle:
  wheel_radius_m: 0.165     # m
  track_m: 0.555            # left-right wheel centre distance, m
  track_factor: 1.3         # skid-steer slip/track factor chi (dimensionless, >= 1)
  max_v_mps: 1.0            # m/s
  max_omega_rps: 2.0        # rad/s
  max_accel_mps2: 1.5       # m/s^2
  max_alpha_rps2: 4.0       # rad/s^2
  max_wheel_rate_rps: 6.06  # rad/s
  wheel_torque_nm: 40.0     # per wheel, N m
  tyre_friction: 0.9        # tyre friction coefficient (dimensionless)
  lateral_friction_ratio: 0.5   # sideways / rolling-direction friction (dimensionless)
  ground_friction: 1.0      # terrain friction coefficient (dimensionless)
