<?xml version="1.0"?>
<package format="3">
  <name>nanuk_sim</name>
  <version>0.1.0</version>
  <description>Headless Bullet simulator of a Nanuk-like skid-steer UGV with terrain generators, simulated LiDAR and the full-stack launch files.</description>
  <maintainer email="dev@example.org">UGV navigation team</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
</package>
