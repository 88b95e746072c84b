# Parameters common to every parameter set. The values that differ between the sets live in
# sets/<set>/local_corrector.yaml, loaded after this file (corrector.launch param_set:=...):
#   paper      the paper's values (section III.B): the paper's rules per cloud, no additions
#   robot      a real robot's values, each with its reason from the vehicle and the sensor (the default)
#   sim_tuned  the values tuned in closed loop on nanuk_sim's terrains (sim_stack.launch; never on a robot)
# Private parameters of the LocalCorrector nodelet / node (SlopeMonitorParams, ObstacleSteeringParams
# and the wrapper). The reconfigurable ones are in cfg/LocalCorrector.cfg (rqt_reconfigure / dynparam).
# Every value here and in sets/paper/ is the struct default; README_core.md tabulates the three sets, and
# test/test_lidar_corrector_params.py checks that all these places agree.

# --- Wrapper ---
frame_id: base_link          # frame of the obstacle cloud (must equal GroundSegmentation's target_frame) (frame id)
sync_queue_size: 5           # exact-time pairing queue of obstacle_points / ground_plane (count)
check_rate_hz: 20.0          # rate of the stale-input check, of BLIND commands and diagnostics (Hz)
warn_period_s: 5.0           # throttle period of the bad-input warnings (s)
stale_timeout_s: 0.3         # no input pair for this long (ROS time): BLIND (s); a 10 Hz LiDAR misses 3 scans
stop_when_blind: true        # BLIND overrides with v = omega = 0 (true) or only reports, no correction (false) (bool)
memory_frame: odom           # fixed frame of the obstacle memory (TF memory_frame -> frame_id); "" = no memory (frame id)
memory_tf_timeout_s: 0.0     # longest wait for the TF at the cloud's stamp, else the latest is used; none at all: memory cleared (s, wall clock)
memory_resolution_m: 0.1     # cell size of the obstacle memory grid, one remembered point per cell (m)

# --- Slope monitor (section III.B.2, Algorithm 1) ---
window_size: 40              # N: recent slopes in the sliding window (count)
k_warn: 1.0                  # tau_warn = mean + k_warn * std, eq. 6 (dimensionless)
k_crit: 3.0                  # tau_crit = mean + k_crit * std, eq. 6 (dimensionless)
min_warn_margin: 0.035       # tau_warn is at least mean + this, so flat-ground noise never warns (rad, 2 deg)
min_crit_margin: 0.087       # tau_crit is at least mean + this (rad, 5 deg)
min_samples: 10              # fewer slopes in the window: NOMINAL unless above max_slope (count)
max_slope: 0.5236            # theta above this is CRITICAL whatever the window says; <= 0 disables (rad, 30 deg)

# --- Obstacle steering (section III.B.3, base_link: x forward, y left) ---
corridor_half_width: 0.75    # corridor: |y| <= this, half the vehicle width (0.335) plus a 0.415 margin (m)
min_obstacle_points: 5       # fewer obstacle points in the corridor: no obstacle (count)
tau_skew: 0.2                # tau: |S| >= tau is a skewed height distribution, eq. 9 (dimensionless)
omega_max: 1.0               # omega_max: limit of the avoidance turn rate, eq. 11 (rad/s)
v_nominal: 0.5               # forward speed when nothing is ahead (m/s)
v_max: 1.0                   # escape speed, eq. 12 (m/s)
escape_distance: 0.5         # D_escape: D below this triggers the escape, eq. 12 (m)
escape_omega_gain: 5.0       # escape turn rate = this * omega_base, eq. 12 (dimensionless)
tie_side: 1                  # side when |S| < tau and h_left == h_right: 1 left, -1 right (sign)
avoid_only_on_warn: false    # true: avoid only in slope state WARN (Algorithm 1 literally) (bool)
halt_duration: 1.0           # emergency (slope CRITICAL): standstill first (s)
backup_duration: 2.0         # emergency: then reverse for this long (s)
backup_speed: 0.3            # emergency: reversing speed, v = -this (m/s)
# --- Decision stability and persistence (not in the paper): side_reset_time, avoid_corridor_margin,
#     memory_duration_s, clearance_width, memory_radius_m are per parameter set ---
