<launch>
  <!-- The path adjuster alone. use_corrector:=false is the baseline (no corrector topics waited for).
       Topics are relative: push this into a namespace or remap to move them. -->
  <arg name="use_corrector" default="true"/>
  <arg name="require_points" default="$(arg use_corrector)"/>
  <arg name="config" default="$(find path_adjuster)/config/path_adjuster.yaml"/>
  <arg name="linear_speed" default="0.8"/>   <!-- m/s -->
  <arg name="use_local_path" default="false"/>  <!-- the fused method: follow local_path while fresh -->
  <arg name="override_ns" default="corrector"/> <!-- who may override: corrector (paper) | local_planner (fused) -->
  <arg name="stale_timeout" default=""/>        <!-- watchdog age limit (s); empty: the config's -->
  <node pkg="path_adjuster" type="path_adjuster_node" name="path_adjuster" output="screen">
    <rosparam command="load" file="$(arg config)"/>
    <param name="use_corrector" value="$(arg use_corrector)"/>
    <param name="require_points" value="$(arg require_points)"/>
    <param name="linear_speed" value="$(arg linear_speed)"/>
    <param name="use_local_path" value="$(arg use_local_path)"/>
    <param if="$(eval arg('stale_timeout') != '')" name="stale_timeout" value="$(arg stale_timeout)"/>
    <!-- the fused planner stops and backs out through the override; after it, no straight-on hold -->
    <param if="$(arg use_local_path)" name="rejoin_hold_distance" value="0.0"/>
    <remap from="corrector/cmd_vel" to="$(arg override_ns)/cmd_vel"/>
    <remap from="corrector/override" to="$(arg override_ns)/override"/>
    <remap from="corrector/state" to="$(arg override_ns)/state"/>
  </node>
</launch>
