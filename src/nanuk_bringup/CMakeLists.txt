cmake_minimum_required(VERSION 3.0.2)
project(nanuk_bringup)

# Launch files and the RViz configuration only; pytest in test/ (run by scripts/run_tests).
find_package(catkin REQUIRED)
catkin_package()

install(DIRECTORY launch rviz DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
