# One decision of the LocalCorrector nodelet and every number behind it (SI units, angles in radians).
# header.stamp is the stamp of the cloud the decision was made from (the time of a BLIND decision
# when no input arrived); header.frame_id is base_link.
Header header

# Slope monitor (paper eq. 4-6: theta = acos(n.z / |n|), tau_warn = mu + sigma, tau_crit = mu + 3 sigma)
uint8 NOMINAL = 0
uint8 WARN = 1
uint8 CRITICAL = 2
float64 slope               # current ground slope theta (rad)
float64 slope_mean          # mean of the sliding window mu_theta (rad)
float64 slope_std           # standard deviation of the window sigma_theta (rad)
float64 tau_warn            # warning threshold in force (rad)
float64 tau_crit            # critical threshold in force (rad)
uint32 window_fill          # slopes in the window (count)
uint8 slope_state           # NOMINAL, WARN or CRITICAL

# Obstacle in the corridor ahead (base_link; heights relative to the ground plane)
bool obstacle               # non-ground points in the corridor ahead
uint32 corridor_points      # non-ground points in the corridor (count)
float64 width               # W = y_max - y_min, paper eq. 7 (m)
float64 distance            # D = min x, paper eq. 8 (m)
float64 height_mean         # mean obstacle height, negative for pits (m)
float64 height_median       # median obstacle height (m)
float64 height_std          # standard deviation of the heights (m)
float64 skewness            # Pearson skewness S = 3 (mean - median) / std, paper eq. 9 (dimensionless)
float64 height_left         # h_L, median height of the points with y > 0 (m)
float64 height_right        # h_R, median height of the points with y < 0 (m)
int8 side                   # turn direction: +1 left, -1 right, 0 none
float64 turn_angle          # theta_turn = atan(W_turn / D), paper eq. 10 (rad)
float64 y_min               # rightmost obstacle point in the corridor, base_link y (m)
float64 y_max               # leftmost obstacle point in the corridor, base_link y (m)
float64 turn_width          # W_turn, the width in eq. 10: W, or with clearance_width the lateral shift
                            # that clears the obstacle on the chosen side (m)
bool skewed                 # |S| >= tau_skew (paper eq. 9): the side follows the sign of S
bool side_kept              # the side is the one kept from an earlier cloud (side_reset_time), not chosen
                            # from this cloud's S and h_L/h_R
uint32 flank_points         # obstacle points beside the corridor, corridor_half_width < |y| <= flank_half_width (count)
float64 flank_half_width    # half width of the flank test: corridor_half_width, + avoid_corridor_margin
                            # while a side is kept (m)

# Command
uint8 NONE = 0              # no correction: the path follower keeps control
uint8 AVOID = 1             # turning away from an obstacle (paper eq. 10-11)
uint8 ESCAPE = 2            # obstacle closer than d_escape: v = v_max, omega = 5 omega_base (paper eq. 12)
uint8 EMERGENCY_HALT = 3    # slope above tau_crit: stop
uint8 EMERGENCY_BACKUP = 4  # slope above tau_crit after the halt: back up or turn hard
uint8 BLIND = 5             # no usable input (stale, invalid cloud, no plane): stop
uint8 action
bool override               # the corrector owns cmd_vel (AVOID, ESCAPE, EMERGENCY_*, BLIND)
float64 linear_velocity     # commanded v (m/s)
float64 angular_velocity    # commanded omega, positive = left (rad/s)
string reason               # one line in words: why this action

# Segmentation
uint32 ground_points        # points labelled ground (count)
uint32 obstacle_points      # points labelled non-ground (count)
float64 segmentation_time   # wall time GroundSegmentation spent on the cloud (s)
float64 latency             # wall time from cloud arrival at GroundSegmentation to this command (s)
