cmake_minimum_required(VERSION 3.10)
project(terrain_local_planner)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
add_compile_options(-Wall -Wextra)

# Sources are collected by folder (re-run cmake, e.g. catkin_make --force-cmake, after adding a file):
#   src/core/*.cpp      ROS-free core: TerrainMap, Traversability, LocalPlanner   -> terrain_local_planner_core
#   src/python/*.cpp    pybind11 module terrain_local_planner.core                 -> core (Python)
#   test/test_*.cpp     gtest, one file per core class                            -> terrain_local_planner_test
# The core links dem_global_planner's A* library (dem_global_planner_core, exported by its catkin_package).
file(GLOB CORE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/core/*.cpp)
file(GLOB BINDING_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/python/*.cpp)
file(GLOB CORE_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/test/test_*.cpp)
file(GLOB PY_SCRIPTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scripts/*)
#   src/ros/*.cpp       ROS wrapper + nodelet                                       -> terrain_local_planner_nodelets
#   src/ros/nodes/*.cpp standalone node of the same class                          -> local_planner_node
file(GLOB ROS_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/ros/*.cpp)
file(GLOB NODE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/ros/nodes/*.cpp)

find_package(catkin REQUIRED COMPONENTS dem_global_planner roscpp nodelet pluginlib std_msgs std_srvs geometry_msgs nav_msgs
  sensor_msgs message_filters tf2 tf2_ros tf2_eigen diagnostic_updater dynamic_reconfigure message_generation)
find_package(Eigen3 REQUIRED)
catkin_python_setup()

add_message_files(FILES LocalPlannerState.msg)
generate_messages(DEPENDENCIES std_msgs)
generate_dynamic_reconfigure_options(cfg/LocalPlanner.cfg)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES terrain_local_planner_core
  CATKIN_DEPENDS dem_global_planner roscpp nodelet std_msgs std_srvs geometry_msgs nav_msgs sensor_msgs message_filters
    tf2_ros diagnostic_updater dynamic_reconfigure message_runtime
  DEPENDS EIGEN3
)

include_directories(include ${catkin_INCLUDE_DIRS} ${EIGEN3_INCLUDE_DIR})

# ---- Core (ROS-free) -------------------------------------------------------------
add_library(terrain_local_planner_core ${CORE_SOURCES})
# Only the A* library of dem_global_planner, not its ROS dependencies (${catkin_LIBRARIES}).
if(TARGET dem_global_planner_core)
  target_link_libraries(terrain_local_planner_core PUBLIC dem_global_planner_core)
else()
  find_library(DEM_GLOBAL_PLANNER_CORE dem_global_planner_core PATHS ${dem_global_planner_LIBRARY_DIRS})
  if(NOT DEM_GLOBAL_PLANNER_CORE)  # find_library(... REQUIRED) is CMake >= 3.18
    message(FATAL_ERROR "dem_global_planner_core not found in ${dem_global_planner_LIBRARY_DIRS}: build dem_global_planner first")
  endif()
  target_link_libraries(terrain_local_planner_core PUBLIC ${DEM_GLOBAL_PLANNER_CORE})
endif()
set_target_properties(terrain_local_planner_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
# The core neither traps on floating-point exceptions nor reads errno after a math call: without these two
# guarantees GCC keeps a branch per compare and a libm call per sqrt, and the per-cell loops (window
# filters, slopes, classes) do not vectorise. Neither flag changes a computed value.
target_compile_options(terrain_local_planner_core PRIVATE -fno-trapping-math -fno-math-errno)

# ---- ROS wrapper: nodelet + standalone node (one class) ---------------------------
add_library(terrain_local_planner_nodelets ${ROS_SOURCES})
target_link_libraries(terrain_local_planner_nodelets terrain_local_planner_core ${catkin_LIBRARIES})
add_dependencies(terrain_local_planner_nodelets ${PROJECT_NAME}_generate_messages_cpp ${PROJECT_NAME}_gencfg)
set(NODE_TARGETS)
foreach(node_src ${NODE_SOURCES})
  get_filename_component(node_name ${node_src} NAME_WE)
  add_executable(${node_name} ${node_src})
  target_link_libraries(${node_name} terrain_local_planner_nodelets ${catkin_LIBRARIES})
  list(APPEND NODE_TARGETS ${node_name})
endforeach()
install(TARGETS terrain_local_planner_nodelets ${NODE_TARGETS}
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(DIRECTORY launch config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

# ---- Python binding: terrain_local_planner.core ----------------------------------
# Built into the devel space's copy of the Python package (like lidar_local_corrector.core).
if(BINDING_SOURCES)
  set(Python3_EXECUTABLE ${PYTHON_EXECUTABLE})
  if(CMAKE_VERSION VERSION_LESS 3.18)
    find_package(Python3 REQUIRED COMPONENTS Interpreter Development)  # no Development.Module before CMake 3.18
  else()
    find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
  endif()
  find_package(pybind11 REQUIRED)
  pybind11_add_module(terrain_local_planner_py ${BINDING_SOURCES})
  target_link_libraries(terrain_local_planner_py PRIVATE terrain_local_planner_core)
  set_target_properties(terrain_local_planner_py PROPERTIES
    OUTPUT_NAME core
    LIBRARY_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_PYTHON_DESTINATION})
  install(TARGETS terrain_local_planner_py LIBRARY DESTINATION ${CATKIN_PACKAGE_PYTHON_DESTINATION})
endif()

install(TARGETS terrain_local_planner_core
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
if(PY_SCRIPTS)
  catkin_install_python(PROGRAMS ${PY_SCRIPTS} DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endif()

# ---- Tests -------------------------------------------------------------------------
if(CATKIN_ENABLE_TESTING AND CORE_TESTS)
  catkin_add_gtest(terrain_local_planner_test ${CORE_TESTS})
  # GTest's main(): Noetic's catkin names it GTEST_MAIN_LIBRARIES, Debian's catkin (and CMake >= 3.20) the
  # GTest::gtest_main target, CMake < 3.20's FindGTest GTest::Main. No target: catkin found no GTest (it says so).
  if(TARGET terrain_local_planner_test)
    if(GTEST_MAIN_LIBRARIES)
      target_link_libraries(terrain_local_planner_test terrain_local_planner_core ${GTEST_MAIN_LIBRARIES})
    elseif(TARGET GTest::gtest_main)
      target_link_libraries(terrain_local_planner_test terrain_local_planner_core GTest::gtest_main)
    else()
      target_link_libraries(terrain_local_planner_test terrain_local_planner_core GTest::Main)
    endif()
  endif()
endif()
if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  add_rostest(test/ros/reconfigure.test)
  add_rostest(test/ros/frozen_clock.test)
endif()
