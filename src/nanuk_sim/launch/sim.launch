<!-- The simulator alone: roslaunch nanuk_sim sim.launch terrain:=pits seed:=3 real_time_factor:=1 -->
<launch>
  <arg name="terrain" default="pits"/>              <!-- flat|pits|slopes|rugged|mixed|file:PATH.tif|bundle:DIR -->
  <arg name="seed" default="0"/>
  <arg name="real_time_factor" default="1.0"/>      <!-- 0 = as fast as possible -->
  <arg name="course_length_m" default="40.0"/>
  <arg name="ns" default="/"/>
  <arg name="odometry" default="realistic"/>        <!-- realistic (wheel odometry + GNSS localisation) | perfect (odom = truth) -->
  <arg name="gnss_preset" default=""/>              <!-- GNSS degradations: '' none | outage (nanuk_sim README, GNSS outages and multipath) -->
  <param name="/use_sim_time" value="true"/>
  <group ns="$(arg ns)">
    <node pkg="nanuk_sim" type="sim_node" name="sim" output="screen" required="true">
      <rosparam command="load" file="$(find nanuk_sim)/config/sim.yaml"/>
      <param name="terrain" value="$(arg terrain)"/>
      <param name="seed" value="$(arg seed)"/>
      <param name="real_time_factor" value="$(arg real_time_factor)"/>
      <param name="course_length_m" value="$(arg course_length_m)"/>
      <param name="odometry" value="$(arg odometry)"/>
      <param name="gnss/preset" value="$(arg gnss_preset)"/>
    </node>
  </group>
</launch>
