cmake_minimum_required(VERSION 3.0.2)
project(birs_planner)

find_package(catkin REQUIRED COMPONENTS birs_msgs)
# Pure-Python core library under src/birs_planner/, importable without ROS.
catkin_python_setup()
catkin_package(CATKIN_DEPENDS birs_msgs)

install(DIRECTORY launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
