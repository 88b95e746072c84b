cmake_minimum_required(VERSION 3.0.2)
project(nanuk_bringup)

# Launch files, the RViz configuration and scripts/stack_health; pytest in test/ (run by scripts/run_tests).
find_package(catkin REQUIRED)
catkin_package()

install(DIRECTORY launch rviz DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
catkin_install_python(PROGRAMS scripts/stack_health DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
