<launch>
  <!-- Global planner over a DEM cost-map bundle (written by preprocess_dem).
       roslaunch dem_global_planner global_planner.launch bundle:=DIR [nodelet:=true] [manager:=NAME] -->
  <arg name="bundle" doc="cost-map bundle directory (holds costmap.tif)"/>
  <arg name="nodelet" default="false" doc="true: run as nodelet dem_global_planner/GlobalPlannerNodelet"/>
  <arg name="manager" default="global_planner_manager"
       doc="nodelet manager to load into (started here when start_manager is true)"/>
  <arg name="start_manager" default="true" doc="with nodelet:=true, start the nodelet manager too"/>
  <arg name="config" default="$(find dem_global_planner)/config/global_planner.yaml" doc="parameter file"/>

  <group unless="$(arg nodelet)">
    <node pkg="dem_global_planner" type="global_planner_node" name="global_planner" output="screen" required="true">
      <rosparam command="load" file="$(arg config)"/>
      <param name="bundle" value="$(arg bundle)"/>
    </node>
  </group>

  <group if="$(arg nodelet)">
    <node if="$(arg start_manager)" pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="screen"/>
    <node pkg="nodelet" type="nodelet" name="global_planner" output="screen"
          args="load dem_global_planner/GlobalPlannerNodelet $(arg manager)">
      <rosparam command="load" file="$(arg config)"/>
      <param name="bundle" value="$(arg bundle)"/>
    </node>
  </group>
</launch>
