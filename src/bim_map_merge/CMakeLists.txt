cmake_minimum_required(VERSION 3.0.2)
project(bim_map_merge C)

find_package(catkin REQUIRED COMPONENTS birs_msgs)
# Pure-Python core library under src/bim_map_merge/, importable without ROS.
catkin_python_setup()
catkin_package(CATKIN_DEPENDS birs_msgs)

# The scan update kernel (hit and miss cells of a scan), loaded by bim_map_merge.scan_native
# through ctypes (lands in devel/lib).
add_library(bim_map_merge_scan SHARED src/bim_map_merge_scan.c)
target_compile_options(bim_map_merge_scan PRIVATE -O3 -fno-math-errno -fno-trapping-math -std=c99 -Wall -Wextra)
target_link_libraries(bim_map_merge_scan m)
install(TARGETS bim_map_merge_scan LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

install(DIRECTORY launch config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
