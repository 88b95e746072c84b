# Parameters of the mission node (private namespace). README.md of nanuk_mission has the rules.
map_frame: map                 # frame of waypoints, goals and the track (frame id)
robot_frame: base_link         # the vehicle's frame looked up in TF (frame id)
default_tolerance_m: 1.0       # arrival radius of a waypoint without its own, m (keep >= path_adjuster's goal_tolerance)
leg_timeout_s: 600.0           # time limit of one leg, s of ROS time (0 = none)
total_timeout_s: 3600.0        # time limit of the mission, s of ROS time (0 = none)
stuck_time_s: 60.0             # no progress of stuck_distance_m for this long = stuck, s
stuck_distance_m: 0.5          # m
tip_over_deg: 45.0             # tilt from vertical (TF attitude) that counts as tipped over, degrees
localisation_timeout_s: 2.0    # newest map -> base_link older than this = localisation lost, s
blocked_timeout_s: 60.0        # the local planner BLOCKED for this long without a break = blocked, s
state_grace_s: 2.0             # local planner states and global paths this soon after a leg's goal are not judged, s
max_goal_resends: 3            # a global path to another goal is answered with the leg's goal again, at most this often per leg
speed_window_s: 10.0           # the measured speed (ETA) is the distance over this window, s
rate_hz: 10.0                  # mission loop (pose, rules), Hz of ROS time
feedback_rate_hz: 2.0          # action feedback, Hz
costmap_wait_s: 10.0           # how long a goal waits for the planner's global_costmap, s
pose_wait_s: 5.0               # how long a goal waits for the map -> base_link pose, s
track_dir: ""                  # folder of the exported tracks (GeoJSON, GPX, CSV); "" = not written (a goal's track_dir overrides)
sim_events_topic: ""           # simulation only: nanuk_sim's sim/events (TIPPED_OVER, STUCK); "" on a robot
