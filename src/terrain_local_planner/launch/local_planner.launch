<!-- The fused method's local planner (terrain map + traversability + local A*), as a nodelet in an existing
     manager (the corrector's: zero-copy from GroundSegmentation) or as a standalone node (nodelet:=false).
     Inputs: ground_points, obstacle_points (GroundSegmentation), global_path, TF odom -> base_link -> lidar.
     Outputs: local_path, local_map (+ local_map/hazards, local_map/cells), local_planner/state, local_planner/cmd_vel and
     local_planner/override (stop / back out), /diagnostics.
     roslaunch terrain_local_planner local_planner.launch manager:=corrector_manager -->
<launch>
  <arg name="nodelet" default="true" doc="true: a nodelet in manager; false: a standalone node"/>
  <arg name="manager" default="corrector_manager" doc="nodelet manager to load into (it must exist)"/>
  <arg name="config" default="$(find terrain_local_planner)/config/local_planner.yaml"/>
  <arg name="prior_bundle" default="" doc="DEM cost-map bundle dir used as the prior of far unobserved cells"/>
  <arg name="sensor_frame" default="lidar" doc="frame of the LiDAR (its origin starts every ray)"/>
  <arg name="prior_map_topic" default="" doc="without prior_bundle: an OccupancyGrid whose lethal cells stay lethal while unobserved"/>
  <arg name="replan_service" default="replan" doc="the global planner's replan service; empty: none (NO_ROUTE after BLOCKED)"/>

  <node if="$(arg nodelet)" pkg="nodelet" type="nodelet" name="local_planner"
        args="load terrain_local_planner/LocalPlanner $(arg manager)" output="screen">
    <rosparam command="load" file="$(arg config)"/>
    <param name="prior_bundle" value="$(arg prior_bundle)"/>
    <param name="sensor_frame" value="$(arg sensor_frame)"/>
    <param name="replan_service" value="$(arg replan_service)"/>
    <param name="prior_map_topic" value="$(arg prior_map_topic)"/>
  </node>
  <node unless="$(arg nodelet)" pkg="terrain_local_planner" type="local_planner_node" name="local_planner"
        output="screen">
    <rosparam command="load" file="$(arg config)"/>
    <param name="prior_bundle" value="$(arg prior_bundle)"/>
    <param name="sensor_frame" value="$(arg sensor_frame)"/>
    <param name="replan_service" value="$(arg replan_service)"/>
    <param name="prior_map_topic" value="$(arg prior_map_topic)"/>
  </node>
</launch>
