# Parameters of global_planner_node / GlobalPlannerNodelet (private namespace). See README_node.md.
# ~bundle (the cost-map bundle directory) or ~map_topic (a latched OccupancyGrid to plan on when there is no
# bundle) is set by the launch file's bundle:=DIR / map_topic:=TOPIC argument.
cost_weight: 1.0              # k in the step cost step_length_m * (1 + k * (C_a + C_b) / 2), dimensionless, >= 0
                              # (C in [0, 1]: k = 1 makes the costliest cells twice as expensive per metre)
snap_to_traversable: false    # true: an untraversable start/goal moves to the nearest traversable cell (bool)
snap_radius_m: 50.0           # largest snapping distance, metres
local_costmap_size_m: 30.0    # side of the square local_costmap around the robot, metres
local_costmap_rate_hz: 1.0    # local_costmap publishing rate, Hz (0 = off)
map_frame: map                # frame of the cost map, paths and grids (frame id)
robot_frame: base_link        # robot frame looked up in TF for the start and the local_costmap (frame id)
tf_timeout_s: 0.5             # how long a goal or make_plan request waits for TF, seconds
pose_max_age_s: 1.0           # diagnostics: a robot pose (TF) older than this is reported stale (WARN), seconds
filled_cost_penalty: 1.0      # added to the [0,1] cost of cells filled over DEM voids (band `filled`), cost units
filled_traversable: true      # false: cells filled over DEM voids are not traversable
path_straightening: true      # any-angle post-pass over the 8-connected A* path (straight segments, each costed
                              # exactly over the cells it crosses, never costlier than the run it replaces);
                              # global_path is densified to poses at most one cell apart (bool)
observed_topic: local_map/hazards  # the fused local planner's hazards, uninflated (100 lethal), merged at each replan; "" = no replan service
overlay_clear_radius_m: 1.0   # observed-obstacle cells this close to the vehicle are cleared before a replan, metres
same_route_tolerance_m: 1.0   # a replanned route this close to the followed one everywhere is SAME_ROUTE, metres
