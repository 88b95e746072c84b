<?xml version="1.0"?>
<package format="3">
  <name>nanuk_sim</name>
  <version>0.1.0</version>
  <description>Headless Bullet simulator of a Nanuk-like skid-steer UGV: terrain generators, simulated LiDAR, simulated odometry and localisation, lock-step, and the outcomes (goal, stuck, tipped, hazard entry) its events report. Needs no package of the navigation stack.</description>
  <maintainer email="dev@example.org">UGV navigation team</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <exec_depend>python3-tqdm</exec_depend>       <!-- scripts/gnss_outage_study: progress over the seeds -->
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>rosgraph</exec_depend>        <!-- sim_node: the master's system state (the start waits for connections) -->
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>diagnostic_updater</exec_depend>   <!-- /diagnostics (sim_node) -->
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>   <!-- sim/movers -->
  <exec_depend>nanuk_description</exec_depend>   <!-- urdf/nanuk.urdf and its dimensions -->
  <exec_depend>nav_geometry</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-rasterio</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-pyproj</exec_depend>   <!-- gnss/fix: map -> WGS84 (sim_node) -->
  <exec_depend>python3-pybullet-pip</exec_depend>   <!-- Bullet: rosdep installs it with pip (scripts/setup: the venv) -->
  <!-- embreex (Embree ray casting) is optional: without it the LiDAR casts rays with Bullet (lidar.py). -->
  <!-- No package of the stack: nanuk_evaluation's sim_stack.launch puts the stack (nanuk_bringup) on the
       simulator. A bundle:DIR terrain reads the bundle with dem_global_planner's loader when that package is
       importable, else with rasterio directly (sources.py). -->
  <!-- pybullet 3.2.6 comes from the workspace .venv (scripts/setup), put on PYTHONPATH by the env hook. -->
  <test_depend>rostest</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pyproj</test_depend>
  <test_depend>python3-skimage</test_depend>
</package>
