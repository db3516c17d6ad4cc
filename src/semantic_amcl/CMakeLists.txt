cmake_minimum_required(VERSION 3.0.2)
project(semantic_amcl)

find_package(catkin REQUIRED COMPONENTS birs_msgs)
# Pure-Python core library under src/semantic_amcl/, importable without ROS.
catkin_python_setup()
catkin_package(CATKIN_DEPENDS birs_msgs)

install(DIRECTORY launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(DIRECTORY config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
