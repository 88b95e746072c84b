cmake_minimum_required(VERSION 3.10)
project(path_adjuster)

# Python package src/path_adjuster (ROS-free core), node scripts in scripts/, one message.
find_package(catkin REQUIRED COMPONENTS rospy std_msgs geometry_msgs nav_msgs diagnostic_msgs
  message_generation)
catkin_python_setup()

add_message_files(FILES AdjusterStatus.msg)
generate_messages(DEPENDENCIES std_msgs)

catkin_package(CATKIN_DEPENDS rospy std_msgs geometry_msgs nav_msgs diagnostic_msgs message_runtime)

catkin_install_python(PROGRAMS scripts/path_adjuster_node scripts/straight_path_publisher
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY launch config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  # The node alone under a real roscore (no simulator needed).
  file(GLOB PACKAGE_ROSTESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/test/ros/*.test)
  foreach(t ${PACKAGE_ROSTESTS})
    add_rostest(${t})
  endforeach()

  # Workspace-level full-stack tests (<workspace>/test/full_stack/*.test: simulator + corrector + adjuster).
  # They are registered here because add_rostest needs a package; their test node
  # (test/ros/full_stack_check) lives in this package so roslaunch finds it. Registered only when
  # the packages they launch are part of this build (not filtered out by CATKIN_WHITELIST_PACKAGES).
  get_filename_component(WORKSPACE_ROOT ${PROJECT_SOURCE_DIR}/../.. ABSOLUTE)
  file(GLOB FULL_STACK_ROSTESTS CONFIGURE_DEPENDS ${WORKSPACE_ROOT}/test/full_stack/*.test)
  if(FULL_STACK_ROSTESTS AND "nanuk_evaluation" IN_LIST CATKIN_ORDERED_PACKAGES
     AND "lidar_local_corrector" IN_LIST CATKIN_ORDERED_PACKAGES)
    foreach(t ${FULL_STACK_ROSTESTS})
      add_rostest(${t})
    endforeach()
  elseif(FULL_STACK_ROSTESTS)
    message(STATUS "path_adjuster: full-stack rostests skipped: nanuk_evaluation and lidar_local_corrector "
      "are not both in this build (CATKIN_WHITELIST_PACKAGES)")
  endif()
endif()
