cmake_minimum_required(VERSION 3.0.2)
project(nanuk_sim)

find_package(catkin REQUIRED COMPONENTS message_generation std_msgs geometry_msgs)
catkin_python_setup()

add_message_files(FILES SimEvent.msg)
add_service_files(FILES Reset.srv)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)

# source devel/setup.bash also puts <workspace>/.venv site-packages (pybullet) on PYTHONPATH.
catkin_add_env_hooks(50-nanuk-venv SHELLS sh DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/env-hooks)

catkin_package(CATKIN_DEPENDS message_runtime std_msgs geometry_msgs)

catkin_install_python(PROGRAMS scripts/sim_node scripts/gnss_outage_study DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY config launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  add_rostest(test/ros/sim_alone.test)
  add_rostest(test/ros/odometry_realistic.test)
  add_rostest(test/ros/odometry_perfect.test)
  add_rostest(test/ros/gnss_outage.test)
  add_rostest(test/ros/start_gate.test)
endif()
