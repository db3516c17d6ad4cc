<?xml version="1.0"?>
<package format="2">
  <name>birs_msgs</name>
  <version>0.1.0</version>
  <description>Messages, services and actions of BIRS (BIM-Informed Robot Supervision): rooms, doors, semantic routes, the semantic (occupancy + material class) map, equipment and UWB ranges.</description>
  <maintainer email="birs@example.org">BIRS team</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>actionlib_msgs</depend>
  <exec_depend>message_runtime</exec_depend>
</package>
