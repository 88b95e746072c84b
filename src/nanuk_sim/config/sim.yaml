# nanuk_sim sim_node parameters (load into the node's private namespace). Units in every comment.
terrain: pits               # flat|pits|slopes|rugged|mixed|file:/abs/path.tif|bundle:/abs/bundle_dir
seed: 0                     # terrain and LiDAR-noise seed (integer)
course_length_m: 40.0       # procedural: goal at (course_length_m, 0) m; bundle: length of path cropped, m
course_width_m: 24.0        # lateral extent of procedural terrains / width of a bundle crop, m
movers: auto                # moving bodies (movers.py): auto = kind dynamic / a file carrying them, on = every terrain, off = none
movers_rate_hz: 10.0        # sim/movers (ground-truth boxes) publications per sim second, Hz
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
  report_period_s: 10.0     # log the lock-step summary (waits per topic) every this many s (sim); 0: at exit only
lidar_worker: true          # cast LiDAR scans in a worker process, overlapping physics (bool; false: in the node)
physics_rate_hz: 100.0      # fixed physics step rate, Hz
solver_iterations: 20       # Bullet solver iterations per step (count)
clock_rate_hz: 100.0        # /clock publications per sim second, Hz
clock_on_outputs: false     # also tick /clock on every step publishing odom/TF or taking a scan (bool)
odom_rate_hz: 50.0          # odom, ground_truth/odom, TF odom->base_link and (realistic) TF map->odom rate, Hz (sim time)
odometry: realistic         # realistic: simulated wheel odometry + GNSS localisation (below; nanuk_sim/odometry.py)
                            # perfect: odom = the true pose, map->odom a static identity (comparison only)
# Realistic odometry: the per-trial errors are drawn from the seed (stream separate from the LiDAR noise).
wheel_odometry:
  # Heading from a yaw-rate gyro: every field UGV of this class carries an IMU, and its odometry filter
  # takes yaw from the gyro because skid-steer wheel yaw depends on the terrain (Mandow et al. 2007,
  # "Experimental kinematics for wheeled skid-steer mobile robots", IROS: the ICR / track factor changes
  # with the surface). wheels = heading from the wheels alone (the errors marked "wheels").
  heading_source: gyro
  scale_error_std: 0.02             # distance scale error, fraction (1 sigma, per trial): tyre radius under
                                    # load, pressure and terrain give 1-3 % on outdoor skid-steer vehicles
  distance_noise_m_per_sqrt_m: 0.005  # random-walk distance noise, m per sqrt(m)
  slip_noise_ratio: 0.3             # distance noise per metre of slip (|wheel-rate speed - body speed| +
                                    # |sideways speed|), m/m (1 sigma): odometry degrades where wheels slip
  gyro_scale_error_std: 0.005       # gyro scale factor error, fraction (1 sigma, per trial): MEMS datasheets
                                    # give ~1 % sensitivity tolerance (e.g. ADIS16470 class)
  gyro_bias_std_deg_per_h: 10.0     # residual gyro bias after the standstill calibration, deg/h (1 sigma, per
                                    # trial): the in-run bias stability of an industrial MEMS IMU (ADIS16470: 8 deg/h)
  gyro_arw_deg_per_sqrt_h: 0.3      # gyro angle random walk, deg/sqrt(h) (ADIS16470: 0.34)
  yaw_scale_error_std: 0.05         # wheels: heading error per radian turned, fraction (1 sigma, per trial):
                                    # the effective track factor varies ~5-10 % between surfaces (Mandow 2007)
  yaw_drift_std_deg_per_m: 0.15     # wheels: heading drift per metre, deg/m (1 sigma, per trial): a 0.2 %
                                    # left/right effective radius difference over a 0.72 m effective track
                                    # (Borenstein & Feng 1996, UMBmark, report errors of this order)
  yaw_noise_rad_per_sqrt_rad: 0.02  # wheels: heading random walk, rad per sqrt(rad turned)
  slip_yaw_noise_rad_per_m: 0.05    # wheels: heading noise per metre of slip, rad/m (1 sigma)
gnss:
  # GNSS fixes of base_link at rate_hz: RTK-float class (u-blox ZED-F9P class receiver with corrections but
  # no fixed ambiguities: decimetres; a fixed solution would be 0.01 m + 1 ppm, without corrections 1.5 m
  # CEP). RTK because following a 40 m course to a 1 m goal tolerance needs decimetre localisation; float
  # rather than fixed to stay on the pessimistic side. A consumer receiver (u-blox M8 class, ~2.5 m CEP):
  # white_sigma_m 1.0, bias_sigma_m 1.8.
  rate_hz: 5.0                      # fix rate, Hz (sim time)
  white_sigma_m: 0.25               # independent noise of each fix, per axis, m (1 sigma)
  bias_sigma_m: 0.25                # slowly varying error (multipath, atmosphere), per axis, m (1 sigma)
  bias_time_s: 100.0                # its correlation time (first-order Gauss-Markov), s
  # Degradations (nanuk_sim/gnss.py; README "GNSS outages and multipath"): all off by default. gnss/fix is
  # NO_FIX in an outage; the localiser then dead-reckons on the wheel odometry.
  preset: ""                        # "" (none) | outage: the long-mission model (gnss.GNSS_PRESETS: 60 s every
                                    # 300 m from 100 m, random 4/h of 5-30 s, multipath 12/h of 4 m for 2-8 s,
                                    # the localiser's gate on); a parameter below set to other than its
                                    # default wins over the preset
  outage_first_m: 0.0               # distance schedule: the first outage after this distance driven, m
  outage_every_m: 0.0               # ... then one every this distance, m (0 = no distance schedule)
  outage_first_s: 0.0               # time schedule: the first outage this long after the start, s (sim)
  outage_every_s: 0.0               # ... then one every this long, s (0 = no time schedule)
  outage_length_s: 60.0             # length of each scheduled outage, s (sim)
  random_outage_rate_per_h: 0.0     # random outages (Poisson) per hour of sim time (0 = none)
  random_outage_min_s: 5.0          # their length, uniform in [min, max], s
  random_outage_max_s: 30.0
  multipath_rate_per_h: 0.0         # multipath episodes (Poisson) per hour of sim time (0 = none): every fix of an
                                    # episode is biased; the receiver still reports its usual sigma
  multipath_bias_m: 3.0             # the bias, in a random direction, m
  multipath_min_s: 2.0              # episode length, uniform in [min, max], s
  multipath_max_s: 8.0
localisation:
  # The smallest honest filter (robot_localization is not in Debian): a 3-state EKF (map x, y, yaw)
  # predicted with the odometry increment between fixes, updated with each fix; map->odom jumps a
  # little at each fix. It assumes independent fixes, so it cannot remove the GNSS bias.
  fix_sigma_m: 0.0                  # fix 1 sigma the filter assumes, per axis, m; 0 = the receiver's
                                    # (sqrt(white^2 + bias^2))
  along_m_per_sqrt_m: 0.03          # odometry distance uncertainty, m per sqrt(m)
  lateral_m_per_sqrt_m: 0.02        # odometry sideways uncertainty, m per sqrt(m)
  yaw_rad_per_sqrt_m: 0.003         # odometry heading uncertainty, rad per sqrt(m)
  yaw_rad_per_sqrt_rad: 0.01        # ... and per sqrt(rad turned)
  xy_m_per_sqrt_s: 0.005            # position uncertainty growth at standstill, m per sqrt(s)
  init_yaw_sigma_deg: 1.0           # the start heading is known to this, deg (1 sigma; position from the first fix)
  gate_chi2: 0.0                    # Mahalanobis gate on each fix's innovation, chi-square 2 dof (0 = off;
                                    # 13.8 = 99.9 %): a fix beyond it is rejected (multipath)
  gate_scale_std: 0.03              # gate: odometry scale error allowed over the distance dead-reckoned since
                                    # the last accepted fix, fraction (1 sigma; the 3-state EKF has no scale state)
  gate_max_rejected_s: 15.0         # gate: after rejecting every fix this long, take the next one, s (sim)
cmd_timeout_s: 0.2          # hold the last cmd_vel this long, then zero, s (sim time): the base's watchdog
cmd_stamped: false          # take the command from cmd_vel_stamped (TwistStamped) instead of cmd_vel; listed in
                            # sync/topics, each command carries its own lock-step stamp (sim_stack.launch)
stuck_time_s: 5.0           # STUCK after this long without progress while commanded to move, s
stuck_distance_m: 0.2       # progress = moving more than this, m ...
stuck_yaw_rad: 0.35         # ... or turning more than this, rad
tip_over_deg: 60.0          # TIPPED_OVER when body z is this far from vertical, deg
event_rate_hz: 20.0         # hazard / stuck / goal checks per sim second, Hz
terrain_cloud_step_m: 0.3   # spacing of the latched terrain_cloud for RViz, m
prior_map:                  # the latched sim/prior_map, the blind prior of the global planner
  resolution_m: 0.25        # its cell, m (0.5 closed passages of 1.3 vehicle widths in the observed overlay;
                            # 0.1 let map-to-odom corrections clear observed cells seen a cell off)
  edge_margin_m: 1.0        # its cells this close to the terrain's edge are lethal (the world ends), m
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
  # the tiled world (nanuk_sim/tiles.py, README "A world at DEM scale"):
  tiled: auto               # auto: tiles above max_cells cells | on: always | off: never (too big = error)
  max_cells: 4000000.0      # largest one-raster crop, cells
  tile_m: 25.6              # tile side, m
  load_radius_m: 40.0       # tiles this close to the vehicle are in the LiDAR's ray world, m
  physics_cells: 257        # side of the physics heightfield window around the vehicle, cells (odd)
  cache_tiles: 32           # computed tiles kept in memory (LRU), count
  hazards_per_100m: 4.0     # sub-DEM hazards drawn per 100 m of path, count
  on_route_share: 0.5       # share of them on the path (within 0.3 m), the rest beside it
  families: pit,bump,trench,side_slope   # the hazard families drawn
  apart_m: 3.0              # least gap between two hazards' reaches, m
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
  backend: embree           # ray caster: embree (Embree 4 via embreex, one thread, ~4x less CPU per scan) | bullet (rayTestBatch);
                            # embree falls back to bullet, with a warning, when embreex is not importable
vehicle:                    # wheel radius, track and the wheel speed / torque limits: from the URDF (nanuk_description)
  track_factor: 1.3         # skid-steer slip/track factor chi (dimensionless, >= 1)
  max_v_mps: 1.0            # m/s
  max_omega_rps: 2.0        # rad/s
  max_accel_mps2: 1.5       # m/s^2
  max_alpha_rps2: 4.0       # rad/s^2
  tyre_friction: 0.9        # tyre friction coefficient (dimensionless)
  lateral_friction_ratio: 0.5   # sideways / rolling-direction friction (dimensionless)
  ground_friction: 1.0      # terrain friction coefficient (dimensionless)
