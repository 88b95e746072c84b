cmake_minimum_required(VERSION 3.10)
project(nanuk_mission)

# Python package src/nanuk_mission (ROS-free cores: waypoint files, georeference, mission logic, track export,
# waypoint validation), the mission node and the run_mission client in scripts/, the Mission action.
find_package(catkin REQUIRED COMPONENTS actionlib_msgs geometry_msgs std_msgs terrain_local_planner
  message_generation)
catkin_python_setup()

add_message_files(FILES Waypoint.msg)
add_action_files(FILES Mission.action)
generate_messages(DEPENDENCIES actionlib_msgs geometry_msgs std_msgs terrain_local_planner)

catkin_package(CATKIN_DEPENDS actionlib_msgs geometry_msgs std_msgs terrain_local_planner message_runtime)

catkin_install_python(PROGRAMS scripts/mission_node scripts/run_mission
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY launch config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  # test/ros/*.test: mission_refusal.test (the real global planner, no simulator). mission_sim.test (the
  # simulator and the fused stack, sim_stack.launch) is nanuk_evaluation's: it depends on this package.
  # The pytest files in test/ are run by pytest (pytest.ini).
  file(GLOB MISSION_ROSTESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/test/ros/*.test)
  foreach(t ${MISSION_ROSTESTS})
    add_rostest(${t})
  endforeach()
endif()
