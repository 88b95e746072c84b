<?xml version="1.0"?>
<package format="3">
  <name>lidar_local_corrector</name>
  <version>0.1.0</version>
  <description>LiDAR local corrector: ground segmentation, slope monitor and pit/bump steering (C++ core, PCL nodelets, Python binding).</description>
  <maintainer email="dev@example.org">UGV navigation team</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
</package>
