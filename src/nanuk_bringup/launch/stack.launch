<launch>
  <!-- The navigation stack of one method, without the vehicle's drivers or the simulator: the global path
       (straight line or the DEM planner), GroundSegmentation + LocalCorrector (paper) or GroundSegmentation
       + LocalPlanner (fused), and the path adjuster, the only node publishing cmd_vel.
       Included by robot_stack.launch (a real robot) and nanuk_evaluation's sim_stack.launch (the simulator);
       they add the remaps, the clock and what the vehicle's side provides. All topics are relative. -->
  <arg name="method" default="paper"/>            <!-- paper (corrector + adjuster) | baseline (adjuster only) |
                                                       fused (terrain map + local planner + adjuster) -->
  <arg name="planner" default="straight"/>        <!-- straight | dem (A* on a DEM bundle) | map (A* on a latched
                                                       OccupancyGrid, map_topic); dem and map replan round what
                                                       the fused method observes (service replan) -->
  <arg name="bundle" default=""/>                 <!-- cost-map bundle folder for planner:=dem -->
  <arg name="map_topic" default="map"/>           <!-- the OccupancyGrid for planner:=map (map_server's map) -->
  <arg name="start_x" default=""/>                <!-- straight path start and goal in map (m); empty: the latched -->
  <arg name="start_y" default=""/>                <!-- sim/start and sim/goal topics give them -->
  <arg name="goal_x" default=""/>
  <arg name="goal_y" default=""/>
  <arg name="param_set" default="robot"/>         <!-- the corrector's parameter set (lidar_local_corrector config/sets/):
                                                       robot | paper | sim_tuned (robot_stack.launch refuses it) -->
  <arg name="segmentation_mode" default=""/>      <!-- paper | robust; empty: lidar_local_corrector's config -->
  <arg name="corrector_config" default="$(find lidar_local_corrector)/config/local_corrector.yaml"/>
  <arg name="cpu_dma_latency_us" default=""/>     <!-- PM QoS bound on CPU wake-up (us; 0 poll, -1 off); empty: the config's -->
  <arg name="local_planner_config" default="$(find terrain_local_planner)/config/local_planner.yaml"/>
  <arg name="prior_bundle" default="$(arg bundle)"/>  <!-- fused: DEM bundle whose cost is the prior of far unobserved cells -->
  <arg name="lidar_frame" default="lidar"/>       <!-- fused: the LiDAR's frame (its origin starts every ray) -->
  <arg name="adjuster_config" default="$(find path_adjuster)/config/path_adjuster.yaml"/>
  <arg name="linear_speed" default="0.8"/>        <!-- adjuster cruise speed (m/s) -->
  <arg name="adjuster_stale_timeout" default=""/> <!-- the adjuster's watchdog age limit (s); empty: its config's (0.25) -->
  <arg name="rviz" default="false"/>              <!-- RViz with rviz/stack.rviz -->
  <arg name="mission" default="false"/>           <!-- true: the mission node (nanuk_mission, action "mission"; needs
                                                       planner:=dem or map); lat/lon waypoints through the bundle -->
  <arg name="checked_method" value="$(eval arg('method') if arg('method') in ('paper', 'baseline', 'fused') else method_must_be_paper_baseline_or_fused)"/>
  <arg name="use_corrector" value="$(eval arg('checked_method') == 'paper')"/>
  <arg name="use_fused" value="$(eval arg('method') == 'fused')"/>
  <arg name="use_segmentation" value="$(eval arg('method') in ('paper', 'fused'))"/>

  <include if="$(eval arg('planner') == 'straight')" file="$(find path_adjuster)/launch/straight_path.launch">
    <arg name="start_x" value="$(arg start_x)"/>
    <arg name="start_y" value="$(arg start_y)"/>
    <arg name="goal_x" value="$(arg goal_x)"/>
    <arg name="goal_y" value="$(arg goal_y)"/>
  </include>
  <include if="$(eval arg('planner') == 'dem')" file="$(find dem_global_planner)/launch/global_planner.launch">
    <arg name="bundle" value="$(arg bundle)"/>
  </include>
  <include if="$(eval arg('planner') == 'map')" file="$(find dem_global_planner)/launch/global_planner.launch">
    <arg name="map_topic" value="$(arg map_topic)"/>
  </include>

  <include if="$(arg use_segmentation)" file="$(find lidar_local_corrector)/launch/corrector.launch">
    <arg name="with_local_corrector" value="$(arg use_corrector)"/>
    <arg name="mode" value="$(arg segmentation_mode)"/>
    <arg name="corrector_config" value="$(arg corrector_config)"/>
    <arg name="param_set" value="$(arg param_set)"/>
    <arg name="cpu_dma_latency_us" value="$(arg cpu_dma_latency_us)"/>
  </include>
  <!-- fused: the local planner in the segmentation's nodelet manager (zero-copy clouds) -->
  <include if="$(arg use_fused)" file="$(find terrain_local_planner)/launch/local_planner.launch">
    <arg name="config" value="$(arg local_planner_config)"/>
    <arg name="prior_bundle" value="$(arg prior_bundle)"/>
    <arg name="sensor_frame" value="$(arg lidar_frame)"/>
    <arg name="replan_service" value="$(eval '' if arg('planner') == 'straight' else 'replan')"/>
    <arg name="prior_map_topic" value="$(eval arg('map_topic') if arg('planner') == 'map' else '')"/>
  </include>

  <include file="$(find path_adjuster)/launch/path_adjuster.launch">
    <arg name="use_corrector" value="$(arg use_segmentation)"/>
    <arg name="use_local_path" value="$(arg use_fused)"/>
    <arg name="override_ns" value="$(eval 'local_planner' if arg('use_fused') else 'corrector')"/>
    <arg name="config" value="$(arg adjuster_config)"/>
    <arg name="linear_speed" value="$(arg linear_speed)"/>
    <arg name="stale_timeout" value="$(arg adjuster_stale_timeout)"/>
  </include>

  <include if="$(arg mission)" file="$(find nanuk_mission)/launch/mission.launch">
    <arg name="bundle" value="$(arg bundle)"/>
  </include>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find nanuk_bringup)/rviz/stack.rviz"/>
</launch>
