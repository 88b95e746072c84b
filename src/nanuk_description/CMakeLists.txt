cmake_minimum_required(VERSION 3.0.2)
project(nanuk_description)

# urdf/nanuk.urdf and the Python reader of its dimensions (src/nanuk_description); pytest in test/.
find_package(catkin REQUIRED)
catkin_python_setup()
catkin_package()

install(DIRECTORY urdf meshes DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
