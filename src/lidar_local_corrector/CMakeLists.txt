cmake_minimum_required(VERSION 3.0.2)
project(lidar_local_corrector)
find_package(catkin REQUIRED)
catkin_package()
