<?xml version="1.0"?>
<package format="3">
  <name>nanuk_mission</name>
  <version>0.1.0</version>
  <description>Waypoint missions: the mission node (actionlib action nanuk_mission/Mission) drives the stack through a list of waypoints (WGS84 lat/lon or map x/y, from a message or a GeoJSON / GPX / CSV file), refuses unusable waypoints before anything reaches the base, reports leg, distance left, ETA and the local planner's state, ends reached or failed with the reason, and exports the driven track as GeoJSON / GPX / CSV and RViz markers. run_mission is its command-line client.</description>
  <maintainer email="dev@example.org">UGV navigation team</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>actionlib_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>std_msgs</depend>
  <depend>terrain_local_planner</depend>   <!-- LocalPlannerState, in the action's feedback -->
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>actionlib</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>dem_global_planner</exec_depend>   <!-- the bundle's georeference (bundle.py), the A* binding -->
  <exec_depend>nav_geometry</exec_depend>        <!-- Polyline, tilt of a quaternion -->
  <exec_depend>nanuk_sim</exec_depend>           <!-- SimEvent, only with ~sim_events_topic (simulation) -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-pyproj</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <test_depend>rostest</test_depend>
  <test_depend>python3-pytest</test_depend>
</package>
