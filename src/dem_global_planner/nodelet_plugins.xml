<library path="lib/libdem_global_planner_ros">
  <class name="dem_global_planner/GlobalPlannerNodelet" type="dem_global_planner::GlobalPlannerNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Global planner over a DEM cost-map bundle: publishes global_costmap and local_costmap, plans
      global_path with A* on move_base_simple/goal and the make_plan service.</description>
  </class>
</library>
