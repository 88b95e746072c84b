<launch>
  <!-- The mission node (action server "mission"): roslaunch nanuk_mission mission.launch [bundle:=DIR]
       [origin_lat:=DEG origin_lon:=DEG] [track_dir:=DIR]. Needs the stack's global planner (planner:=dem or map:
       global_costmap, move_base_simple/goal, global_path) and TF map -> base_link. Topics are relative. -->
  <arg name="bundle" default=""/>        <!-- cost-map bundle (georeference of lat/lon waypoints); empty: global_planner/bundle -->
  <arg name="origin_lat" default=""/>    <!-- without a bundle: lat/lon (degrees) of map (0, 0), for lat/lon waypoints -->
  <arg name="origin_lon" default=""/>
  <arg name="track_dir" default=""/>     <!-- folder of the exported tracks; empty: none (run_mission track-dir option) -->
  <arg name="sim_events" default=""/>    <!-- simulation only: sim/events (the simulator's TIPPED_OVER, STUCK) -->
  <arg name="localisation_error" default=""/>   <!-- simulation only: sim/localisation_error (reported at each waypoint) -->
  <arg name="config" default="$(find nanuk_mission)/config/mission.yaml"/>
  <node pkg="nanuk_mission" type="mission_node" name="mission" output="screen">
    <rosparam command="load" file="$(arg config)"/>
    <param name="bundle" value="$(arg bundle)"/>
    <param if="$(eval arg('origin_lat') != '')" name="origin_lat" value="$(arg origin_lat)"/>
    <param if="$(eval arg('origin_lon') != '')" name="origin_lon" value="$(arg origin_lon)"/>
    <param if="$(eval arg('track_dir') != '')" name="track_dir" value="$(arg track_dir)"/>
    <param name="sim_events_topic" value="$(arg sim_events)"/>
    <param name="localisation_error_topic" value="$(arg localisation_error)"/>
  </node>
</launch>
