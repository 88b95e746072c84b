<!-- The LiDAR local corrector alone: GroundSegmentation + LocalCorrector, as nodelets in one manager
     (zero-copy between them) or as two standalone nodes (nodelet:=false).
     Inputs: points (sensor_msgs/PointCloud2, any frame with a TF to base_link).
     Outputs (relative to ns): ground_points, obstacle_points, ground_plane, corrector/cmd_vel,
     corrector/override, corrector/state, corrector/markers; /diagnostics.
     roslaunch lidar_local_corrector corrector.launch points:=/velodyne_points -->
<launch>
  <arg name="ns" default="/" doc="namespace of the corrector's topics and nodes"/>
  <arg name="points" default="points" doc="input cloud topic (remapped to the nodelet's 'points')"/>
  <arg name="nodelet" default="true" doc="true: nodelets in one manager; false: two standalone nodes"/>
  <arg name="manager" default="corrector_manager" doc="nodelet manager name (in ns)"/>
  <arg name="start_manager" default="true" doc="false: load into an existing manager (e.g. the LiDAR driver's)"/>
  <arg name="num_worker_threads" default="2" doc="threads of the nodelet manager"/>
  <arg name="launch_prefix" default="" doc="prefix of the manager / node processes, e.g. 'nice -n -10' (real-time loop)"/>
  <arg name="param_set" default="robot" doc="named parameter set, config/sets/SET/: paper (the paper's values) |
       robot (a real robot's, each with its reason) | sim_tuned (tuned on nanuk_sim; never on a robot)"/>
  <arg name="segmentation_config" default="$(find lidar_local_corrector)/config/ground_segmentation.yaml"
       doc="common GroundSegmentation parameters (the set's file is loaded over them)"/>
  <arg name="corrector_config" default="$(find lidar_local_corrector)/config/local_corrector.yaml"
       doc="common LocalCorrector parameters (the set's file is loaded over them)"/>
  <arg name="set_dir" value="$(find lidar_local_corrector)/config/sets/$(arg param_set)"/>
  <arg name="mode" default="" doc="paper | robust; empty: the value in segmentation_config"/>
  <arg name="target_frame" default="base_link" doc="frame of the outputs; the cloud is transformed into it"/>
  <arg name="stale_timeout_s" default="" doc="BLIND (corrector) and stale (segmentation diagnostics) after this long without input (s); empty: the configs'"/>
  <arg name="num_threads" default="" doc="threads segmenting one cloud (count); empty: the config's"/>
  <arg name="with_local_corrector" default="true" doc="false: GroundSegmentation only (the fused method plans on its clouds instead)"/>
  <arg name="cpu_dma_latency_us" default="" doc="PM QoS bound on CPU wake-up latency while running (us; 0: idle CPUs poll; -1: off); empty: the config's"/>

  <group ns="$(arg ns)">
    <node if="$(eval nodelet and start_manager)" pkg="nodelet" type="nodelet" name="$(arg manager)"
          args="manager" output="screen" launch-prefix="$(arg launch_prefix)">
      <param name="num_worker_threads" value="$(arg num_worker_threads)"/>
    </node>

    <node if="$(arg nodelet)" pkg="nodelet" type="nodelet" name="ground_segmentation"
          args="load lidar_local_corrector/GroundSegmentation $(arg manager)" output="screen">
      <rosparam command="load" file="$(arg segmentation_config)"/>
      <rosparam command="load" file="$(arg set_dir)/ground_segmentation.yaml"/>
      <param if="$(eval mode != '')" name="mode" value="$(arg mode)"/>
      <param name="target_frame" value="$(arg target_frame)"/>
      <param if="$(eval cpu_dma_latency_us != '')" name="cpu_dma_latency_us" value="$(arg cpu_dma_latency_us)"/>
      <param if="$(eval num_threads != '')" name="num_threads" value="$(arg num_threads)"/>
      <param if="$(eval stale_timeout_s != '')" name="stale_timeout_s" value="$(arg stale_timeout_s)"/>
      <remap from="points" to="$(arg points)"/>
    </node>
    <node unless="$(arg nodelet)" pkg="lidar_local_corrector" type="ground_segmentation_node"
          name="ground_segmentation" output="screen" launch-prefix="$(arg launch_prefix)">
      <rosparam command="load" file="$(arg segmentation_config)"/>
      <rosparam command="load" file="$(arg set_dir)/ground_segmentation.yaml"/>
      <param if="$(eval mode != '')" name="mode" value="$(arg mode)"/>
      <param name="target_frame" value="$(arg target_frame)"/>
      <param if="$(eval cpu_dma_latency_us != '')" name="cpu_dma_latency_us" value="$(arg cpu_dma_latency_us)"/>
      <param if="$(eval num_threads != '')" name="num_threads" value="$(arg num_threads)"/>
      <param if="$(eval stale_timeout_s != '')" name="stale_timeout_s" value="$(arg stale_timeout_s)"/>
      <remap from="points" to="$(arg points)"/>
    </node>

    <node if="$(eval nodelet and with_local_corrector)" pkg="nodelet" type="nodelet" name="local_corrector"
          args="load lidar_local_corrector/LocalCorrector $(arg manager)" output="screen">
      <rosparam command="load" file="$(arg corrector_config)"/>
      <rosparam command="load" file="$(arg set_dir)/local_corrector.yaml"/>
      <param name="frame_id" value="$(arg target_frame)"/>
      <param if="$(eval stale_timeout_s != '')" name="stale_timeout_s" value="$(arg stale_timeout_s)"/>
    </node>
    <node if="$(eval not nodelet and with_local_corrector)" pkg="lidar_local_corrector" type="local_corrector_node"
          name="local_corrector" output="screen" launch-prefix="$(arg launch_prefix)">
      <rosparam command="load" file="$(arg corrector_config)"/>
      <rosparam command="load" file="$(arg set_dir)/local_corrector.yaml"/>
      <param name="frame_id" value="$(arg target_frame)"/>
      <param if="$(eval stale_timeout_s != '')" name="stale_timeout_s" value="$(arg stale_timeout_s)"/>
    </node>
  </group>
</launch>
