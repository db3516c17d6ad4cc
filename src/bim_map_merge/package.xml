<?xml version="1.0"?>
<package format="2">
  <name>bim_map_merge</name>
  <version>0.1.0</version>
  <description>Log-odds merging of laser scans into the BIM occupancy grid and detection of what changed on site.</description>
  <maintainer email="birs@example.org">BIRS team</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>birs_msgs</build_depend>
  <exec_depend>birs_msgs</exec_depend>
  <exec_depend>birs_planner</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>move_base_msgs</exec_depend>
  <exec_depend>actionlib</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <test_depend>rostest</test_depend>
  <test_depend>jackal_sim2d</test_depend>
</package>
