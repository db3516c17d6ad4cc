<!-- bim_map_merge merger: laser scans merged into the BIM grid, map changes detected and persisted.
     roslaunch bim_map_merge merger.launch [database:=site.birs.xml] [building:=...] [rasterize_building:=true]
     By default the prior comes from /semantic_map (birs_planner's map server) and changes are
     committed through the planner server (/birs/set_map_changes); with database:=FILE the node
     writes them to that BIRS database itself. rasterize_building:=true builds the prior from
     building:= (no map server needed). Defaults for AMCL-localized robots: config/merger.yaml;
     any other parameter: params:=file.yaml (loaded after it). -->
<launch>
  <arg name="database" default=""/>
  <arg name="building" default=""/>
  <arg name="rasterize_building" default="false"/>
  <arg name="scan_topic" default="/scan"/>
  <arg name="map_topic" default="/semantic_map"/>
  <arg name="map_frame" default="map"/>
  <arg name="publish_period" default="1.0"/>
  <arg name="detect_period" default="2.0"/>
  <arg name="params" default=""/>
  <arg name="robots" default="" doc="fleet: robot names ('jackal1 jackal2'): every robot's scans into one map"/>

  <node pkg="bim_map_merge" type="merger" name="merger" output="screen" respawn="true" respawn_delay="1">
    <rosparam command="load" file="$(find bim_map_merge)/config/merger.yaml"/>
    <rosparam if="$(eval params != '')" command="load" file="$(arg params)"/>
    <param name="database" value="$(arg database)"/>
    <param name="building" value="$(arg building)"/>
    <param name="rasterize_building" value="$(arg rasterize_building)"/>
    <param name="scan_topic" value="$(arg scan_topic)"/>
    <param name="map_topic" value="$(arg map_topic)"/>
    <param name="map_frame" value="$(arg map_frame)"/>
    <param name="publish_period" value="$(arg publish_period)"/>
    <param name="detect_period" value="$(arg detect_period)"/>
    <param name="robots" type="str" value="$(arg robots)"/>
  </node>
</launch>
