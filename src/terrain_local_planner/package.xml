<?xml version="1.0"?>
<package format="3">
  <name>terrain_local_planner</name>
  <version>0.1.0</version>
  <description>Method `fused`: a robot-centred rolling terrain map with memory and ray upper bounds, its traversability (step, slope, roughness, negative obstacles, unknown cells), and local replanning with dem_global_planner's A* core (ROS-free C++17 cores with a pybind11 binding).</description>
  <maintainer email="dev@example.org">UGV navigation team</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>dem_global_planner</depend>
  <depend>roscpp</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>         <!-- the global planner's replan (std_srvs/Trigger) -->
  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>message_filters</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_eigen</depend>
  <depend>diagnostic_updater</depend>
  <depend>dynamic_reconfigure</depend>
  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <depend>eigen</depend>
  <build_depend>pybind11-dev</build_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>rosbag</exec_depend>           <!-- scripts: replay_terrain_map, planner_reasons read trial bags -->
  <exec_depend>python3-yaml</exec_depend>     <!-- replay_terrain_map: its config option reads a parameter file -->
  <test_depend>gtest</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>rospy</test_depend>             <!-- test/ros/reconfigure_check -->
  <test_depend>diagnostic_msgs</test_depend>   <!-- test/ros/reconfigure_check -->
  <test_depend>rosgraph_msgs</test_depend>     <!-- test/ros/frozen_clock_check: the /clock it holds still -->
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-yaml</test_depend>
  <test_depend>tf2_msgs</test_depend>          <!-- test/test_replay_terrain_map.py: the bag it writes -->

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
