<launch>
  <!-- The semantic planning stack on a building: map server (BIM grid), planner server
       (building database + semantic planner), waypoint follower (move_base + navigate_to_room),
       campaign server (scan_campaign: the rooms of a storey that need a scan, viewpoint by viewpoint).
       Needs tf map -> base_link from a localization (semantic_amcl) or a simulator. -->
  <arg name="building" default="$(find birs_planner)/data/sample_floor.ifc" doc="IFC file or .birs.xml database"/>
  <arg name="database" default="" doc="BIRS XML database (default: $ROS_HOME/birs/NAME.birs.xml)"/>
  <arg name="reset_database" default="false" doc="re-import the building, discarding what the robot learned"/>
  <arg name="now" default="" doc="fixed ISO date for scan ages (default: wall clock)"/>
  <arg name="resolution" default="0.05"/>
  <arg name="lidar_height" default="0.3"/>
  <arg name="use_merged_map" default="true" doc="avoid obstacles found by bim_map_merge (/merged_map)"/>
  <arg name="cruise_vel_x" default="1.0"/>
  <arg name="storey" default="" doc="the storey at start (name or GlobalId); '' = the storey with the most rooms; /birs/set_storey changes it"/>
  <arg name="site" default="" doc="site file (YAML): lifts and hoists the model lacks or gets wrong (birs_planner.bim.site_file)"/>
  <arg name="follower" default="true" doc="run the waypoint follower (false: a fleet runs one per robot, launch/robot.launch)"/>
  <arg name="campaign" default="true" doc="run the campaign server (/birs/scan_campaign: scan a storey's rooms)"/>
  <arg name="campaign_robots" default="[]" doc="the fleet's robots a campaign is split among (YAML list); [] = the lone robot"/>
  <arg name="coverage_target" default="0.8" doc="scan campaigns: share of each room's floor the lidar must see"/>

  <!-- shared by every BIRS node (map server, planner, follower, simulator, AMCL's map, merger, locator, GUI) -->
  <param name="storey" value="$(arg storey)"/>

  <node pkg="birs_planner" type="map_server" name="map_server" respawn="true" respawn_delay="1">
    <param name="building" value="$(arg building)"/>
    <param name="site" value="$(arg site)"/>
    <param name="resolution" value="$(arg resolution)"/>
    <param name="lidar_height" value="$(arg lidar_height)"/>
  </node>
  <node pkg="birs_planner" type="planner_server" name="planner_server" respawn="true" respawn_delay="1">
    <param name="building" value="$(arg building)"/>
    <param name="site" value="$(arg site)"/>
    <param name="database" value="$(arg database)"/>
    <param name="reset_database" value="$(arg reset_database)"/>
    <param name="now" value="$(arg now)"/>
  </node>
  <node if="$(arg follower)" pkg="birs_planner" type="waypoint_follower" name="waypoint_follower" respawn="true" respawn_delay="1">
    <param name="use_merged_map" value="$(arg use_merged_map)"/>
    <param name="cruise_vel_x" value="$(arg cruise_vel_x)"/>
  </node>
  <node if="$(arg campaign)" pkg="birs_planner" type="campaign_server" name="campaign_server" respawn="true" respawn_delay="1">
    <rosparam param="robots" subst_value="true">$(arg campaign_robots)</rosparam>
    <param name="coverage_target" value="$(arg coverage_target)"/>
    <param name="speed" value="$(eval min(float(cruise_vel_x), 0.8))"/>
  </node>
</launch>
