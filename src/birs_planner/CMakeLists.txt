cmake_minimum_required(VERSION 3.0.2)
project(birs_planner C)

find_package(catkin REQUIRED COMPONENTS birs_msgs)
# Pure-Python core library under src/birs_planner/, importable without ROS.
catkin_python_setup()
catkin_package(CATKIN_DEPENDS birs_msgs)

# The A* search kernel, loaded by birs_planner.navigation.astar through ctypes (lands in devel/lib).
add_library(birs_astar SHARED src/birs_astar.c)
target_compile_options(birs_astar PRIVATE -O3 -fno-math-errno -fno-trapping-math -std=c99 -Wall -Wextra)
target_link_libraries(birs_astar m)

install(TARGETS birs_astar LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(DIRECTORY launch web DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
