# path_adjuster_node parameters (private, ~). Defaults of the code; every value with its unit.
rate: 20.0                 # control loop rate, in ROS time (Hz)
publish_cmd_stamped: true  # also publish cmd_vel_stamped (TwistStamped, stamped with the step): sim lock-step
linear_speed: 0.8          # cruise forward speed v (m/s)
k_p: 0.8                   # cross-track gain of paper eq. 13, omega = k_p atan(e_y) (rad/s per rad)
omega_max: 0.8             # clamp of paper eq. 14 on the adjuster's angular velocity (rad/s)
dead_band: 0.05            # |e_y| below which eq. 13 applies no correction (m)
k_heading: 1.5             # gain on the heading error toward the look-ahead point (1/s)
lookahead: 2.0             # arc length from the projection to the look-ahead point (m)
goal_tolerance: 0.25       # distance to the path's last point that counts as reached (m); below the task's
                           # goal radius minus the localisation error
goal_pass_tolerance: 0.5   # driven past the path's end this close to it also counts as reached (m)
slow_down_radius: 3.0      # distance to the goal inside which the speed ramps down (m)
min_speed_fraction: 0.2    # lowest share of linear_speed kept while ramping down (fraction, 0..1)
turn_in_place_angle: 1.2   # heading error above which v = 0 and the vehicle only turns (rad)
window_behind: 5.0         # projection search window behind the last progress (m)
window_ahead: 20.0         # projection search window ahead of the last progress (m)
reacquire_distance: 8.0    # windowed nearest point farther than this: search the whole path (m)
use_corrector: true        # false for the baseline: corrector topics ignored and never waited for (bool)
require_points: true       # stop when `points` is stale, i.e. the corrector cannot see (bool)
stale_timeout: 0.25        # age after which odom / points / corrector output is stale, ROS time (s): 2 missed
                           # 10 Hz scans, so the vehicle brakes within 0.5 s of a dead input (scripts/kill_matrix)
max_linear: 1.5            # output limit on |v|, also on the corrector's command (m/s)
max_angular: 2.5           # output limit on |omega|, also on the corrector's command (rad/s)
rejoin_hold_distance: 1.0  # after an override ends, drive straight this far before rejoining the path (m); 0 = off
use_local_path: false      # the fused method: follow local_path while fresh, cap v at local_planner/state's speed_limit (bool)
local_path_timeout: 0.5    # a local path or speed limit older than this is not used: the global path is followed (s)
local_min_lookahead: 0.6   # under the local planner's speed limit the local path's look-ahead shrinks in proportion, to this at least (m; 0 = fixed)
odom_min_rate_hz: 10.0     # diagnostics: odom slower than this is a warning (Hz); the control loop runs at 20
odom_max_rate_hz: 200.0    # diagnostics: odom faster than this is a warning (Hz)
points_min_rate_hz: 5.0    # diagnostics: points slower than this is a warning (Hz); a VLP-16 spins at 5-20 Hz
points_max_rate_hz: 20.0   # diagnostics: points faster than this is a warning (Hz)
