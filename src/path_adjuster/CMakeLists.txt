cmake_minimum_required(VERSION 3.0.2)
project(path_adjuster)
find_package(catkin REQUIRED)
catkin_package()
