<?xml version="1.0"?>
<package format="2">
  <name>jackal_sim2d</name>
  <version>0.1.0</version>
  <description>A pybullet simulator of a Clearpath Jackal in the BIM building, with a material-aware lidar and UWB ranges.</description>
  <maintainer email="birs@example.org">BIRS team</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>birs_msgs</build_depend>
  <exec_depend>birs_msgs</exec_depend>
  <exec_depend>birs_planner</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- pybullet comes from PyPI (requirements.txt), it has no Debian package -->
  <test_depend>rostest</test_depend>
</package>
