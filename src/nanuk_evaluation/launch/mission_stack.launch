<launch>
  <!-- A waypoint mission in simulation, what each mission of `scripts/evaluate missions` runs
       (nanuk_evaluation.missions): sim_stack.launch on a DEM bundle whose tiled world follows the mission's route
       (route_csv: the DEM planner's route through the waypoints), plus the mission node (nanuk_mission) on the same
       bundle. The simulator's goal is the start (goal_x, goal_y), so the vehicle stands until the mission's first
       leg; the mission's client (run_mission) sends the waypoints. The mission node reads no ground truth: it gets
       the simulator's map-frame error (sim/localisation_error) only to report it at each waypoint. -->
  <arg name="terrain"/>                            <!-- bundle:DIR -->
  <arg name="route_csv"/>                          <!-- the route the tiled world follows (CSV x_m, y_m in map metres) -->
  <arg name="keep_clear" default=""/>              <!-- "x,y;x,y" map points (m) no sub-DEM hazard is placed near (the waypoints) -->
  <arg name="track_dir" default=""/>               <!-- folder of the mission's exported track -->
  <arg name="world_width_m" default="48.0"/>       <!-- width of the tiled world's corridor along the route (m): room for replans -->
  <arg name="seed" default="0"/>
  <arg name="odometry" default="realistic"/>
  <arg name="gnss_preset" default=""/>
  <arg name="method" default="fused"/>
  <arg name="course_length_m" default="40.0"/>     <!-- the route's length (m): the world is cut along route_csv this far -->
  <arg name="real_time_factor" default="0"/>
  <arg name="wait_for_recorder" default="true"/>
  <arg name="gui" default="false"/>
  <arg name="rviz" default="false"/>
  <arg name="linear_speed" default="0.8"/>
  <arg name="planner" default="dem"/>
  <arg name="bundle" default="$(eval arg('terrain')[7:])"/>
  <arg name="start_x" default=""/>
  <arg name="start_y" default=""/>
  <arg name="start_yaw" default=""/>
  <arg name="goal_x" default=""/>
  <arg name="goal_y" default=""/>

  <include file="$(find nanuk_evaluation)/launch/sim_stack.launch">
    <arg name="terrain" value="$(arg terrain)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="odometry" value="$(arg odometry)"/>
    <arg name="gnss_preset" value="$(arg gnss_preset)"/>
    <arg name="method" value="$(arg method)"/>
    <arg name="course_length_m" value="$(arg course_length_m)"/>
    <arg name="real_time_factor" value="$(arg real_time_factor)"/>
    <arg name="wait_for_recorder" value="$(arg wait_for_recorder)"/>
    <arg name="gui" value="$(arg gui)"/>
    <arg name="rviz" value="$(arg rviz)"/>
    <arg name="linear_speed" value="$(arg linear_speed)"/>
    <arg name="planner" value="$(arg planner)"/>
    <arg name="bundle" value="$(arg bundle)"/>
    <arg name="start_x" value="$(arg start_x)"/>
    <arg name="start_y" value="$(arg start_y)"/>
    <arg name="start_yaw" value="$(arg start_yaw)"/>
    <arg name="goal_x" value="$(arg goal_x)"/>
    <arg name="goal_y" value="$(arg goal_y)"/>
  </include>
  <!-- the simulator (/sim) cuts its tiled world along the mission's route, not the bundle's own path.csv -->
  <param name="sim/bundle/path_csv" value="$(arg route_csv)"/>
  <param name="sim/bundle/tiled" value="on"/>
  <param name="sim/bundle/keep_clear" value="$(arg keep_clear)"/>
  <param name="sim/course_width_m" value="$(arg world_width_m)"/>

  <include file="$(find nanuk_mission)/launch/mission.launch">
    <arg name="bundle" value="$(arg bundle)"/>
    <arg name="track_dir" value="$(arg track_dir)"/>
    <arg name="localisation_error" value="sim/localisation_error"/>
  </include>
</launch>
