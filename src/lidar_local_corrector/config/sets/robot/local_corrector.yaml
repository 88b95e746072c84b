# Parameter set robot, LocalCorrector: for a real UGV (Husky-class, nanuk_description's urdf/nanuk.urdf: 0.98 x 0.669 m,
# wheel radius 0.165 m, ground clearance 0.13 m) with a VLP-16-class LiDAR about 0.5 m above base_link.
# Each value with the reason it has, none from the simulator's hazards.
lookahead_distance: 6.0      # (m) a VLP-16 0.5 m up meets flat ground from ~1.9 m (lowest beam, -15 deg) and
                             # its rings are 0.3-0.5 m apart up to ~6 m: beyond, a pit falls between rings
min_obstacle_height: 0.10    # (m) above the sensor's 3 sigma (3 x 3 cm), under the step the wheel climbs
                             # without a run-up (about 0.6 x the 0.165 m radius)
omega_base: 3.0              # (rad/s) reaches omega_max (1 rad/s) at first sight of a lane-wide obstacle at
                             # the look-ahead (theta_turn = atan(1.5 / 5) = 0.29 rad): the turn must clear
                             # the obstacle within the ~4 m left before the blind zone
v_avoid: 0.35                # (m/s) turn radius v_avoid / omega_max = 0.35 m, about the half width
side_reset_time: 3.0         # (s) the time to drive one vehicle length (1.0 m) at v_avoid: the side is not
                             # switched while the obstacle is still beside the vehicle
avoid_corridor_margin: 0.5   # (m) a flank of about the vehicle's half width beside the corridor
memory_duration_s: 10.0      # (s) the time to pass the blind zone (1.9 m) and the vehicle length (1.0 m) at
                             # v_avoid (8.3 s), rounded up
clearance_width: true        # (bool) turn by the shift that clears the obstacle (a sliver of pit dead ahead
                             # still needs the full shift)
memory_radius_m: 8.0         # (m) the look-ahead plus more than the vehicle's length
