cmake_minimum_required(VERSION 3.10)
project(dem_global_planner)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
add_compile_options(-Wall -Wextra)

# Sources are collected by folder (re-run cmake, e.g. catkin_make --force-cmake, after adding a file):
#   src/core/*.cpp      ROS-free core: A* and the cost-map bundle reader (GDAL)  -> dem_global_planner_core
#                       (src/core/*.h are its internal headers; include/ holds the public ones)
#   src/python/*.cpp    pybind11 module dem_global_planner.astar                  -> astar (Python)
#   src/ros/*.cpp       the GlobalPlanner ROS class and its nodelet              -> dem_global_planner_ros
#   src/ros/nodes/*.cpp standalone nodes (one executable per file)
#   test/test_*.cpp     gtest, one file per core class                           -> dem_global_planner_test
#   test/ros/*.test     rostest launch files
file(GLOB CORE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/core/*.cpp)
file(GLOB BINDING_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/python/*.cpp)
file(GLOB ROS_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/ros/*.cpp)
file(GLOB NODE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/ros/nodes/*.cpp)
file(GLOB CORE_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/test/test_*.cpp)
file(GLOB ROSTESTS CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/test/ros/*.test)
file(GLOB PY_SCRIPTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scripts/*)

set(CATKIN_COMPONENTS roscpp rospy nodelet pluginlib nav_msgs geometry_msgs std_msgs std_srvs diagnostic_msgs diagnostic_updater
                      tf2 tf2_ros tf2_geometry_msgs)
find_package(catkin REQUIRED COMPONENTS ${CATKIN_COMPONENTS})
find_package(GDAL REQUIRED)
catkin_python_setup()

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES dem_global_planner_core
  CATKIN_DEPENDS roscpp nodelet nav_msgs geometry_msgs std_msgs std_srvs diagnostic_msgs diagnostic_updater tf2 tf2_ros
)

include_directories(include ${catkin_INCLUDE_DIRS})

# ---- A* core and bundle reader (ROS-free) -----------------------------------
add_library(dem_global_planner_core ${CORE_SOURCES})
target_link_libraries(dem_global_planner_core PUBLIC GDAL::GDAL)
set_target_properties(dem_global_planner_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

# ---- Python binding: dem_global_planner.astar -------------------------------
# Built into the devel space's copy of the Python package, so `import dem_global_planner.astar` works
# after `source devel/setup.bash` (catkin's generated __init__.py joins it with src/dem_global_planner).
if(BINDING_SOURCES)
  # catkin has already found Python 3, which makes pybind11 use FindPython3's python3_add_library:
  # define it in this directory too, for the interpreter catkin builds with.
  set(Python3_EXECUTABLE ${PYTHON_EXECUTABLE})
  find_package(Python3 REQUIRED COMPONENTS Interpreter Development)
  find_package(pybind11 REQUIRED)
  pybind11_add_module(dem_global_planner_astar ${BINDING_SOURCES})
  target_link_libraries(dem_global_planner_astar PRIVATE dem_global_planner_core)
  set_target_properties(dem_global_planner_astar PROPERTIES
    OUTPUT_NAME astar
    LIBRARY_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_PYTHON_DESTINATION})
  install(TARGETS dem_global_planner_astar LIBRARY DESTINATION ${CATKIN_PACKAGE_PYTHON_DESTINATION})
endif()

# ---- Planner node and nodelet -----------------------------------------------
if(ROS_SOURCES)
  add_library(dem_global_planner_ros ${ROS_SOURCES})
  target_link_libraries(dem_global_planner_ros dem_global_planner_core ${catkin_LIBRARIES})
  foreach(node_src ${NODE_SOURCES})
    get_filename_component(node_name ${node_src} NAME_WE)
    add_executable(${node_name} ${node_src})
    target_link_libraries(${node_name} dem_global_planner_ros ${catkin_LIBRARIES})
    install(TARGETS ${node_name} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
  endforeach()
  install(TARGETS dem_global_planner_core dem_global_planner_ros
    ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
    LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
endif()
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(DIRECTORY launch config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

# ---- Python scripts ---------------------------------------------------------
if(PY_SCRIPTS)
  catkin_install_python(PROGRAMS ${PY_SCRIPTS} DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endif()

# ---- Tests ------------------------------------------------------------------
if(CATKIN_ENABLE_TESTING)
  if(CORE_TESTS)
    catkin_add_gtest(dem_global_planner_test ${CORE_TESTS})
    # GTest's main(): Noetic's catkin names it GTEST_MAIN_LIBRARIES, Debian's catkin (and CMake >= 3.20) the
    # GTest::gtest_main target, CMake < 3.20's FindGTest GTest::Main. No target: catkin found no GTest (it says so).
    if(TARGET dem_global_planner_test)
      target_include_directories(dem_global_planner_test PRIVATE ${PROJECT_SOURCE_DIR}/src/core)  # the internal classes
      if(GTEST_MAIN_LIBRARIES)
        target_link_libraries(dem_global_planner_test dem_global_planner_core ${GTEST_MAIN_LIBRARIES})
      elseif(TARGET GTest::gtest_main)
        target_link_libraries(dem_global_planner_test dem_global_planner_core GTest::gtest_main)
      else()
        target_link_libraries(dem_global_planner_test dem_global_planner_core GTest::Main)
      endif()
    endif()
  endif()
  if(ROSTESTS)
    find_package(rostest REQUIRED)
    foreach(t ${ROSTESTS})
      add_rostest(${t})
    endforeach()
  endif()
endif()
