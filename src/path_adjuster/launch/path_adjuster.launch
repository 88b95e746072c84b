<launch>
  <!-- The path adjuster alone. use_corrector:=false is the baseline (no corrector topics waited for).
       Topics are relative: push this into a namespace or remap to move them. -->
  <arg name="use_corrector" default="true"/>
  <arg name="require_points" default="$(arg use_corrector)"/>
  <arg name="config" default="$(find path_adjuster)/config/path_adjuster.yaml"/>
  <arg name="linear_speed" default="0.8"/>   <!-- m/s -->
  <node pkg="path_adjuster" type="path_adjuster_node" name="path_adjuster" output="screen">
    <rosparam command="load" file="$(arg config)"/>
    <param name="use_corrector" value="$(arg use_corrector)"/>
    <param name="require_points" value="$(arg require_points)"/>
    <param name="linear_speed" value="$(arg linear_speed)"/>
  </node>
</launch>
