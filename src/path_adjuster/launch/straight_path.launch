<launch>
  <!-- Latched straight global_path from the start to the goal. Without start/goal args the latched
       sim/start and sim/goal topics give them. Coordinates in metres in frame_id. -->
  <arg name="frame_id" default="map"/>
  <arg name="spacing" default="1.0"/>  <!-- m between poses -->
  <arg name="start_x" default=""/>
  <arg name="start_y" default=""/>
  <arg name="goal_x" default=""/>
  <arg name="goal_y" default=""/>
  <node pkg="path_adjuster" type="straight_path_publisher" name="straight_path_publisher" output="screen">
    <param name="frame_id" value="$(arg frame_id)"/>
    <param name="spacing" value="$(arg spacing)"/>
    <param name="start_x" value="$(arg start_x)" if="$(eval arg('start_x') != '')"/>
    <param name="start_y" value="$(arg start_y)" if="$(eval arg('start_y') != '')"/>
    <param name="goal_x" value="$(arg goal_x)" if="$(eval arg('goal_x') != '')"/>
    <param name="goal_y" value="$(arg goal_y)" if="$(eval arg('goal_y') != '')"/>
  </node>
</launch>
