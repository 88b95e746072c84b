cmake_minimum_required(VERSION 3.0.2)
project(nanuk_sim)
find_package(catkin REQUIRED)
catkin_package()
