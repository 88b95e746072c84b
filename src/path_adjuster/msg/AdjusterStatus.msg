# One step of the path adjuster (SI units, angles in radians). header.frame_id is the path's frame.
Header header
string mode               # IDLE, ADJUST, OVERRIDE, HOLD, STALE or GOAL
float64 cross_track       # signed cross-track error e_y, positive = path to the vehicle's left (m)
float64 progress          # arc length of the projection from the path start (m)
float64 path_length       # total arc length of the path (m)
float64 distance_to_goal  # straight-line distance to the path's last point (m)
float64 heading_error     # bearing of the look-ahead point minus yaw (rad)
float64 omega_cross       # paper eq. 13 term k_p atan(e_y) after the dead band (rad/s)
float64 omega_heading     # look-ahead heading term (rad/s)
float64 linear_velocity   # published cmd_vel linear.x (m/s)
float64 angular_velocity  # published cmd_vel angular.z (rad/s)
bool goal_reached
string detail             # why the vehicle is stopped (stale inputs, rejected command); empty otherwise
