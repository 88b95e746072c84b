cmake_minimum_required(VERSION 3.0.2)
project(nanuk_evaluation)

# Python package src/nanuk_evaluation (trials, metrics, report, plots, dispatch), the trial recorder node and
# sim_stack.launch. pytest in test/; the full-stack rostests (<workspace>/test/full_stack) are registered by
# path_adjuster, whose full_stack_check node they run; test/ros/stack_isolation_check is one of their nodes.
find_package(catkin REQUIRED)
catkin_python_setup()
catkin_package()

catkin_install_python(PROGRAMS scripts/trial_recorder scripts/scan_throttle DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  add_rostest(test/ros/goal_resend.test)
  add_rostest(test/ros/goal_declared.test)   # a goal the adjuster reports reached, short in truth, ends the trial
  add_rostest(test/ros/mission_sim.test)   # the mission node (nanuk_mission) driving the simulated stack
endif()
