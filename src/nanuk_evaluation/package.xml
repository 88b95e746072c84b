<?xml version="1.0"?>
<package format="3">
  <name>nanuk_evaluation</name>
  <version>0.1.0</version>
  <description>The evaluation protocol (Table II made repeatable): sim_stack.launch (the simulator and a method's stack in lock-step), one trial with the real stack under its own ROS master, the ground-truth trial_recorder, the metrics, the report and its plots, and the Dask dispatch behind scripts/evaluate. Outcomes (goal, stuck, tipped, hazard entry) are nanuk_sim.outcomes, the simulator's own.</description>
  <maintainer email="dev@example.org">UGV navigation team</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>nanuk_sim</exec_depend>          <!-- the simulator, its terrains and outcomes; sim.launch -->
  <exec_depend>nanuk_mission</exec_depend>      <!-- missions: mission.launch, run_mission, the result (trial_recorder in mission mode) -->
  <exec_depend>dem_global_planner</exec_depend> <!-- missions: the bundle, the A* route through the waypoints -->
  <exec_depend>nanuk_bringup</exec_depend>      <!-- stack.launch: the method's nodes -->
  <exec_depend>nanuk_description</exec_depend>  <!-- the footprint of the metrics -->
  <exec_depend>nav_geometry</exec_depend>       <!-- the reference path's geometry, yaw of a pose -->
  <exec_depend>lidar_local_corrector</exec_depend>  <!-- CorrectorState, GroundPlaneStamped (trial_recorder) -->
  <exec_depend>terrain_local_planner</exec_depend>  <!-- LocalPlannerState: a NO_ROUTE ends the trial (trial_recorder) -->
  <exec_depend>path_adjuster</exec_depend>          <!-- AdjusterStatus: a goal declared short of the goal ends the trial (trial_recorder) -->
  <exec_depend>rospy</exec_depend>
  <exec_depend>roslib</exec_depend>
  <exec_depend>roslaunch</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>topic_tools</exec_depend>        <!-- goal relay (planner dem), the bags' cloud throttles -->
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>      <!-- trial_recorder: sim/goal sent again when no global_path came -->
  <exec_depend>tf2_ros</exec_depend>            <!-- trial_recorder: the stack's map -> base_link (localisation error) -->
  <exec_depend>visualization_msgs</exec_depend> <!-- trial_recorder: sim/movers (MarkerArray) -->
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-rasterio</exec_depend>
  <exec_depend>python3-distributed</exec_depend>   <!-- dispatch.py; the key is rosdep/nanuk.yaml's (docs/install.md) -->
  <exec_depend>python3-psutil</exec_depend>        <!-- scripts/soak: RSS and CPU of the nodes -->
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-yaml</exec_depend>         <!-- missions: the missions file -->
  <test_depend>rostest</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-rospkg</test_depend>
  <test_depend>rosgraph</test_depend>
  <test_depend>actionlib</test_depend>         <!-- test/ros/mission_sim_check: the mission's action client -->
  <test_depend>actionlib_msgs</test_depend>
  <test_depend>python3-pyproj</test_depend>    <!-- mission_sim_check: lat/lon of a waypoint by Geod (the oracle) -->
</package>
