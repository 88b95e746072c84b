<?xml version="1.0"?>
<package format="3">
  <name>nav_geometry</name>
  <version>0.1.0</version>
  <description>Planar geometry shared by the navigation packages (ROS-free Python, numpy): angle wrapping, yaw and tilt of a quaternion, polylines (arc lengths, projection, cross-track error). The lowest package: the controller, the simulator and the evaluation all depend on it, it depends on none of them.</description>
  <maintainer email="dev@example.org">UGV navigation team</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>python3-numpy</exec_depend>
  <test_depend>python3-pytest</test_depend>
</package>
