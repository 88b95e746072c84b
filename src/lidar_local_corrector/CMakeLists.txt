cmake_minimum_required(VERSION 3.10)
project(lidar_local_corrector)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
add_compile_options(-Wall -Wextra)

# Sources are collected by folder so that core, binding and ROS wrappers grow independently:
#   src/core/*.cpp      ROS-free core library (Eigen + PCL types)       -> lidar_corrector_core
#   test/test_*.cpp     gtest, one file per core class                   -> lidar_corrector_core_test
#   src/python/*.cpp    pybind11 module lidar_local_corrector.core       -> core (Python)
#   src/ros/*.cpp       nodelets and their shared ROS classes            -> lidar_local_corrector_nodelets
#   src/ros/nodes/*.cpp standalone nodes (one executable per file)
#   msg/*.msg, cfg/*.cfg messages and dynamic_reconfigure
# Re-run cmake (catkin_make --force-cmake) after adding a file.
file(GLOB CORE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/core/*.cpp)
file(GLOB CORE_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/test/test_*.cpp)
file(GLOB BINDING_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/python/*.cpp)
file(GLOB ROS_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/ros/*.cpp)
file(GLOB NODE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/ros/nodes/*.cpp)
file(GLOB MSG_FILES CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR}/msg ${PROJECT_SOURCE_DIR}/msg/*.msg)
file(GLOB CFG_FILES CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/cfg/*.cfg)
file(GLOB ROSTESTS CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/test/ros/*.test)

set(CATKIN_COMPONENTS roscpp rospy nodelet pluginlib sensor_msgs geometry_msgs std_msgs
  visualization_msgs diagnostic_msgs diagnostic_updater tf2 tf2_ros tf2_eigen tf2_sensor_msgs
  pcl_conversions message_generation message_filters dynamic_reconfigure)
find_package(catkin REQUIRED COMPONENTS ${CATKIN_COMPONENTS})
find_package(Eigen3 REQUIRED)
find_package(PCL REQUIRED COMPONENTS common sample_consensus segmentation io)
catkin_python_setup()

if(MSG_FILES)
  add_message_files(FILES ${MSG_FILES})
  generate_messages(DEPENDENCIES std_msgs geometry_msgs)
endif()
if(CFG_FILES)
  generate_dynamic_reconfigure_options(${CFG_FILES})
endif()

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES lidar_corrector_core
  CATKIN_DEPENDS roscpp nodelet sensor_msgs geometry_msgs std_msgs visualization_msgs message_runtime
    message_filters dynamic_reconfigure diagnostic_updater tf2_ros
  DEPENDS EIGEN3 PCL
)

include_directories(include ${catkin_INCLUDE_DIRS} ${EIGEN3_INCLUDE_DIR} ${PCL_INCLUDE_DIRS})
add_definitions(${PCL_DEFINITIONS})

if(CORE_SOURCES)
  add_library(lidar_corrector_core ${CORE_SOURCES})
  target_link_libraries(lidar_corrector_core ${PCL_LIBRARIES})
  set_target_properties(lidar_corrector_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
endif()

if(BINDING_SOURCES AND TARGET lidar_corrector_core)
  # Something earlier (catkin's dependencies) finds Python3 with the Interpreter only, which puts
  # pybind11 on its FindPython path; ask for the module development files of the same interpreter.
  set(Python3_EXECUTABLE ${PYTHON_EXECUTABLE})
  if(CMAKE_VERSION VERSION_LESS 3.18)
    find_package(Python3 REQUIRED COMPONENTS Interpreter Development)  # no Development.Module before CMake 3.18
  else()
    find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
  endif()
  find_package(pybind11 REQUIRED)
  pybind11_add_module(core ${BINDING_SOURCES})
  target_link_libraries(core PRIVATE lidar_corrector_core)
  set_target_properties(core PROPERTIES
    LIBRARY_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_PYTHON_DESTINATION})
endif()

if(ROS_SOURCES AND TARGET lidar_corrector_core)
  add_library(lidar_local_corrector_nodelets ${ROS_SOURCES})
  target_link_libraries(lidar_local_corrector_nodelets lidar_corrector_core ${catkin_LIBRARIES} ${PCL_LIBRARIES})
  add_dependencies(lidar_local_corrector_nodelets ${PROJECT_NAME}_generate_messages_cpp ${PROJECT_NAME}_gencfg)
  set(NODE_TARGETS)
  foreach(node_src ${NODE_SOURCES})
    get_filename_component(node_name ${node_src} NAME_WE)
    add_executable(${node_name} ${node_src})
    target_link_libraries(${node_name} lidar_local_corrector_nodelets ${catkin_LIBRARIES})
    list(APPEND NODE_TARGETS ${node_name})
  endforeach()
  install(TARGETS lidar_local_corrector_nodelets ${NODE_TARGETS}
    ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
    LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
    RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endif()

if(TARGET lidar_corrector_core)
  install(TARGETS lidar_corrector_core
    ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
    LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
endif()
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY launch config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
file(GLOB PACKAGE_SCRIPTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scripts/*)
if(PACKAGE_SCRIPTS)
  catkin_install_python(PROGRAMS ${PACKAGE_SCRIPTS} DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endif()

if(CATKIN_ENABLE_TESTING)
  if(CORE_TESTS AND TARGET lidar_corrector_core)
    catkin_add_gtest(lidar_corrector_core_test ${CORE_TESTS})
    # GTest's main(): Noetic's catkin names it GTEST_MAIN_LIBRARIES, Debian's catkin (and CMake >= 3.20) the
    # GTest::gtest_main target, CMake < 3.20's FindGTest GTest::Main. No target: catkin found no GTest (it says so).
    if(TARGET lidar_corrector_core_test)
      if(GTEST_MAIN_LIBRARIES)
        target_link_libraries(lidar_corrector_core_test lidar_corrector_core ${GTEST_MAIN_LIBRARIES})
      elseif(TARGET GTest::gtest_main)
        target_link_libraries(lidar_corrector_core_test lidar_corrector_core GTest::gtest_main)
      else()
        target_link_libraries(lidar_corrector_core_test lidar_corrector_core GTest::Main)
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
