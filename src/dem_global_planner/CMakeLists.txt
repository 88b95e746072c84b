cmake_minimum_required(VERSION 3.10)
project(dem_global_planner)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
add_compile_options(-Wall -Wextra)

find_package(catkin REQUIRED COMPONENTS roscpp rospy)
catkin_python_setup()

catkin_package(
  INCLUDE_DIRS include
  CATKIN_DEPENDS roscpp
)

include_directories(include ${catkin_INCLUDE_DIRS})

# ---- A* core (ROS-free) ---------------------------------------------------
# (filled by the A* work)

# ---- Planner node and nodelet ----------------------------------------------
# (filled by the planner-node work)

# ---- Python scripts ---------------------------------------------------------
# (filled by the DEM preprocessing work)

# ---- Tests ------------------------------------------------------------------
