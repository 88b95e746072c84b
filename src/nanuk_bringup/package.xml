<?xml version="1.0"?>
<package format="3">
  <name>nanuk_bringup</name>
  <version>0.1.0</version>
  <description>Bring-up of the navigation stack: stack.launch (a method's nodes: global path, ground segmentation with the local corrector or the local planner, path adjuster), robot_stack.launch (the stack on a real robot, with the corrector's robot or paper parameter set; the simulator-tuned set is refused) and the RViz configuration. Needs no simulator: nanuk_evaluation's sim_stack.launch puts the simulator under the same stack.launch.</description>
  <maintainer email="dev@example.org">UGV navigation team</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>dem_global_planner</exec_depend>
  <exec_depend>lidar_local_corrector</exec_depend>
  <exec_depend>terrain_local_planner</exec_depend>
  <exec_depend>path_adjuster</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>   <!-- scripts/stack_health -->
  <exec_depend>rospy</exec_depend>             <!-- scripts/stack_health -->
  <exec_depend>rosgraph</exec_depend>          <!-- scripts/stack_health -->
  <exec_depend>tf2_ros</exec_depend>   <!-- static_map_odom:=true -->
  <exec_depend>rviz</exec_depend>      <!-- only for rviz:=true; scripts/setup installs it with SETUP_RVIZ=1 -->
  <test_depend>nanuk_description</test_depend>   <!-- test_vehicle_dimensions: the planners' values against the URDF -->
  <test_depend>roslaunch</test_depend>
  <test_depend>python3-yaml</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-rospkg</test_depend>
</package>
