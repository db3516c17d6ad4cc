cmake_minimum_required(VERSION 3.0.2)
project(semantic_amcl C)

find_package(catkin REQUIRED COMPONENTS birs_msgs)
# Pure-Python core library under src/semantic_amcl/, importable without ROS.
catkin_python_setup()
catkin_package(CATKIN_DEPENDS birs_msgs)

# The ray casting kernel, loaded by semantic_amcl.map.NativeCaster through ctypes (lands in devel/lib).
add_library(semantic_amcl_raycast SHARED src/semantic_amcl_raycast.c)
# no errno or FP traps needed: lets gcc inline floor/fmin/fmax (NaN and inf semantics unchanged)
target_compile_options(semantic_amcl_raycast PRIVATE -O3 -fno-math-errno -fno-trapping-math -std=c99 -Wall -Wextra)
target_link_libraries(semantic_amcl_raycast m)
install(TARGETS semantic_amcl_raycast LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

install(DIRECTORY launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(DIRECTORY config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
