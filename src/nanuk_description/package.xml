<?xml version="1.0"?>
<package format="3">
  <name>nanuk_description</name>
  <version>0.1.0</version>
  <description>The Nanuk-like UGV's description: urdf/nanuk.urdf (chassis, wheels, LiDAR mount) and the Python reader of its dimensions (footprint, wheel radius, track, wheel limits), the one source of the vehicle's size for the simulator, the metrics and the planners' consistency tests. No simulator, no nodes.</description>
  <maintainer email="dev@example.org">UGV navigation team</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>python3-numpy</exec_depend>
  <test_depend>python3-pytest</test_depend>
</package>
