<?xml version="1.0"?>
<package format="3">
  <name>path_adjuster</name>
  <version>0.1.0</version>
  <description>Path adjuster: cross-track path-following controller, command mux and watchdog (Python node).</description>
  <maintainer email="dev@example.org">UGV navigation team</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
</package>
