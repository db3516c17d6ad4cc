<?xml version="1.0"?>
<!-- Not built by catkin: tests/ is put on ROS_PACKAGE_PATH by tools/with_ros.sh so that
     rostest .test files can name the test nodes in tests/integration/nodes as pkg="birs_tests". -->
<package format="2">
  <name>birs_tests</name>
  <version>0.1.0</version>
  <description>Integration (rostest) and unit (pytest) tests of the BIRS stack.</description>
  <maintainer email="birs@example.org">BIRS team</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>rostest</exec_depend>
</package>
