<launch>
  <!-- The full stack in simulation, what every evaluation trial runs:
         roslaunch nanuk_evaluation sim_stack.launch terrain:=pits seed:=3 method:=paper|baseline|fused rviz:=false
       the simulator (nanuk_sim sim.launch) + the method's stack (nanuk_bringup stack.launch: global path,
       segmentation and corrector or local planner, path adjuster), in lock-step. The global path is a straight
       line from sim/start to sim/goal (what the paper measured against, y = 0), or the DEM global planner when
       terrain is bundle:DIR (planner:=dem|straight overrides). Everything runs on sim time (/clock from the
       simulator). -->
  <arg name="terrain" default="flat"/>            <!-- flat|pits|slopes|rugged|mixed|file:PATH|bundle:DIR -->
  <arg name="seed" default="0"/>                  <!-- terrain and sensor noise seed (integer) -->
  <arg name="odometry" default="realistic"/>      <!-- realistic: simulated wheel odometry + GNSS localisation (the stack never sees the true pose) | perfect: odom = truth, map->odom identity -->
  <arg name="gnss_preset" default=""/>            <!-- simulated GNSS degradations: '' none | outage (60 s without a fix every 300 m, multipath; nanuk_sim README) -->
  <arg name="method" default="paper"/>            <!-- paper (corrector + adjuster) | baseline (adjuster only) |
                                                       fused (terrain map + local planner + adjuster) -->
  <arg name="course_length_m" default="40.0"/>    <!-- distance from the start to the goal (m) -->
  <arg name="real_time_factor" default="1.0"/>    <!-- sim speed over wall clock; 0 = as fast as possible -->
  <arg name="wait_for_recorder" default="false"/> <!-- true: the simulator's clock starts only once ground_truth/odom and sim/events have a
                                                       subscriber (scripts/evaluate's trial_recorder), so no trial starts unrecorded -->
  <arg name="gui" default="false"/>               <!-- accepted for the usual command line; the simulator is headless (pybullet DIRECT) -->
  <arg name="rviz" default="false"/>              <!-- RViz with nanuk_bringup's rviz/stack.rviz -->
  <arg name="linear_speed" default="0.8"/>        <!-- adjuster cruise speed (m/s) -->
  <!-- the adjuster's watchdog (s): faster than real time on a loaded machine its inputs lag sim time by up to
       ~0.4 s (rospy delivery), so the simulation keeps 0.5 s; a robot (and kill_node.test, in real time) 0.25 -->
  <arg name="adjuster_stale_timeout" default="$(eval '0.5' if float(arg('real_time_factor')) == 0 or float(arg('real_time_factor')) > 1 else '')"/>
  <!-- the global path: the DEM planner on a bundle terrain; for fused elsewhere the same planner on the simulator's
       blind prior (sim/prior_map: the terrain's extent, none of its hazards), so that it can replan round what the
       stack observes; a straight line for paper and baseline (what the paper measured against) -->
  <arg name="planner" default="$(eval 'dem' if arg('terrain').startswith('bundle:') else 'map' if arg('method') == 'fused' else 'straight')"/>
  <arg name="bundle" default="$(eval arg('terrain')[7:] if arg('terrain').startswith('bundle:') else '')"/>
  <arg name="start_x" default=""/>                <!-- vehicle start in map (m, m, rad); empty: the terrain's own -->
  <arg name="start_y" default=""/>
  <arg name="start_yaw" default=""/>
  <arg name="goal_x" default=""/>                 <!-- goal in map (m); empty: the terrain's own -->
  <arg name="goal_y" default=""/>
  <arg name="path_from_origin" default="false"/>  <!-- straight path from (0, 0) instead of sim/start (starts off the path) -->
  <arg name="segmentation_mode" default=""/>      <!-- paper | robust; empty: lidar_local_corrector's config -->
  <arg name="param_set" default="sim_tuned"/>      <!-- the corrector's parameter set (lidar_local_corrector config/sets/):
                                                       sim_tuned (tuned on seeds 0-19 of these terrains) | robot | paper -->
  <arg name="corrector_config" default="$(find lidar_local_corrector)/config/local_corrector.yaml"/>
  <arg name="adjuster_config" default="$(find path_adjuster)/config/path_adjuster.yaml"/>
  <arg name="local_planner_config" default="$(find terrain_local_planner)/config/local_planner.yaml"/>
  <arg name="lockstep" default="true"/>             <!-- the simulator waits for the stack (nanuk_sim.lockstep): outcomes independent of machine load -->
  <arg name="sync_margin_s" default="0.02"/>      <!-- lock-step: sim time the simulator may run past a node's next output (s) -->
  <!-- /clock: every node wakes on each tick. 20 Hz lands every timer of the stack (the adjuster's and corrector's
       20 Hz, the 0.25 s and 1 s diagnostics, the global planner's 1 Hz) on a tick; with clock_on_outputs the clock
       also ticks with every odom/TF (50 Hz) and scan, so a node waiting for TF at a cloud's stamp sees it move within
       the lock-step margin: 60 ticks per sim s instead of the simulator's default 100 (nanuk_sim README) -->
  <arg name="clock_rate_hz" default="20.0"/>      <!-- /clock ticks per sim second besides the outputs' (Hz) -->
  <arg name="clock_on_outputs" default="true"/>   <!-- also tick /clock at every odom and scan (bool) -->
  <arg name="checked_method" value="$(eval arg('method') if arg('method') in ('paper', 'baseline', 'fused') else method_must_be_paper_baseline_or_fused)"/>
  <arg name="use_corrector" value="$(eval arg('checked_method') == 'paper')"/>
  <arg name="use_fused" value="$(eval arg('method') == 'fused')"/>
  <arg name="use_segmentation" value="$(eval arg('method') in ('paper', 'fused'))"/>

  <param name="use_sim_time" value="true"/>
  <!-- rospy's log handler reads this at every log call with get_param_cached, a call to the master each time
       while it is unset; true: /rosout messages without the node's topic list (nothing here reads them) -->
  <param name="rosout_disable_topics_generation" value="true"/>

  <include file="$(find nanuk_sim)/launch/sim.launch">
    <arg name="terrain" value="$(arg terrain)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="course_length_m" value="$(arg course_length_m)"/>
    <arg name="real_time_factor" value="$(arg real_time_factor)"/>
    <arg name="odometry" value="$(arg odometry)"/>
    <arg name="gnss_preset" value="$(arg gnss_preset)"/>
  </include>
  <param name="sim/clock_rate_hz" value="$(arg clock_rate_hz)"/>
  <param name="sim/clock_on_outputs" value="$(arg clock_on_outputs)"/>
  <rosparam if="$(arg wait_for_recorder)" param="sim/start_after_subscribers">[ground_truth/odom, sim/events]</rosparam>
  <!-- the straight path comes from a Python node that can start seconds after the simulator on a loaded machine:
       the clock starts once its latched path is out (the DEM planner needs the vehicle's TF first, so not it) -->
  <rosparam if="$(eval arg('planner') == 'straight')" param="sim/start_after_messages">[global_path]</rosparam>

  <!-- the simulator node is /sim (sim.launch): its private start / goal parameters (scripts/evaluate sets them) -->
  <param if="$(eval arg('start_x') != '')" name="sim/start_x" value="$(arg start_x)"/>
  <param if="$(eval arg('start_y') != '')" name="sim/start_y" value="$(arg start_y)"/>
  <param if="$(eval arg('start_yaw') != '')" name="sim/start_yaw" value="$(arg start_yaw)"/>
  <param if="$(eval arg('goal_x') != '')" name="sim/goal_x" value="$(arg goal_x)"/>
  <param if="$(eval arg('goal_y') != '')" name="sim/goal_y" value="$(arg goal_y)"/>
  <!-- lock-step: the corrector stamps corrector/state with its cloud, the adjuster its command (cmd_vel_stamped)
       with its step: the command and its stamp in one message, never one without the other -->
  <group if="$(arg lockstep)">
    <rosparam if="$(arg use_corrector)" param="sim/sync/topics">[corrector/state, cmd_vel_stamped]</rosparam>
    <rosparam if="$(arg use_fused)" param="sim/sync/topics">[local_planner/state, cmd_vel_stamped]</rosparam>
    <rosparam unless="$(arg use_segmentation)" param="sim/sync/topics">[cmd_vel_stamped]</rosparam>
    <param name="sim/cmd_stamped" value="true"/>
    <param name="sim/sync/margin_s" value="$(arg sync_margin_s)"/>
    <!-- under lock-step the cast is on the critical path either way: in-process is faster (bench_sim:
         full stack 2.51x in-process vs 2.22x with the LiDAR worker) -->
    <param name="sim/lidar_worker" value="false"/>
  </group>

  <!-- planner dem: A* on the bundle from the vehicle's TF pose to the simulator's goal (latched sim/goal
       relayed, latched, to the planner's move_base_simple/goal) -->
  <node if="$(eval arg('planner') in ('dem', 'map'))" pkg="topic_tools" type="relay" name="goal_relay"
        args="sim/goal move_base_simple/goal"/>

  <!-- the straight path starts at sim/start (latched by the simulator), or at (0, 0) with path_from_origin -->
  <include file="$(find nanuk_bringup)/launch/stack.launch">
    <arg name="method" value="$(arg method)"/>
    <arg name="planner" value="$(arg planner)"/>
    <arg name="bundle" value="$(arg bundle)"/>
    <arg name="map_topic" value="sim/prior_map"/>
    <arg name="start_x" value="$(eval '0.0' if arg('path_from_origin') else '')"/>
    <arg name="start_y" value="$(eval '0.0' if arg('path_from_origin') else '')"/>
    <arg name="param_set" value="$(arg param_set)"/>
    <arg name="segmentation_mode" value="$(arg segmentation_mode)"/>
    <arg name="corrector_config" value="$(arg corrector_config)"/>
    <arg name="local_planner_config" value="$(arg local_planner_config)"/>
    <arg name="adjuster_config" value="$(arg adjuster_config)"/>
    <arg name="linear_speed" value="$(arg linear_speed)"/>
    <arg name="adjuster_stale_timeout" value="$(arg adjuster_stale_timeout)"/>
    <arg name="rviz" value="$(arg rviz)"/>
  </include>
</launch>
