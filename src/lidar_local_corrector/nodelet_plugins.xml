<library path="lib/liblidar_local_corrector_nodelets">
  <class name="lidar_local_corrector/GroundSegmentation" type="lidar_local_corrector::GroundSegmentationNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Ground / non-ground segmentation of a PointCloud2 (any layout) in base_link: publishes
      ground_points, obstacle_points and ground_plane (GroundPlaneStamped).</description>
  </class>
  <class name="lidar_local_corrector/LocalCorrector" type="lidar_local_corrector::LocalCorrectorNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Slope monitor and pit/bump steering on obstacle_points + ground_plane: publishes
      corrector/cmd_vel, corrector/override, corrector/state, corrector/markers and diagnostics.</description>
  </class>
</library>
