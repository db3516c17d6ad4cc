cmake_minimum_required(VERSION 3.0.2)
project(bim_map_merge)

find_package(catkin REQUIRED COMPONENTS birs_msgs)
# Pure-Python core library under src/bim_map_merge/, importable without ROS.
catkin_python_setup()
catkin_package(CATKIN_DEPENDS birs_msgs)

install(DIRECTORY launch config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
