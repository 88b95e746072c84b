# Top level of the catkin workspace: the source space is this folder (catkin_make --source .),
# packages live under src/. build/ and devel/ carry CATKIN_IGNORE so the package crawl skips them.
cmake_minimum_required(VERSION 3.0.2)
include(/usr/share/catkin/cmake/toplevel.cmake)
