cmake_minimum_required(VERSION 3.0.2)
project(nav_geometry)

# Pure Python (src/nav_geometry), no messages, no nodes; pytest in test/ (run by scripts/run_tests).
find_package(catkin REQUIRED)
catkin_python_setup()
catkin_package()
