<launch>
  <!-- One robot of a fleet, under its namespace (launch/fleet.launch includes it once per robot):
       semantic AMCL (frames NAME/odom, NAME/base_link; initial pose from the fleet file) and the
       waypoint follower (NAME/move_base, NAME/navigate_to_room). Both run on the robot's own
       computer: the <machine> NAME that fleet.launch declares. The shared map (/semantic_map),
       merged map (/merged_map) and planner services (/birs/...) come from the site server. -->
  <arg name="name" doc="the robot's name: its namespace and tf prefix"/>
  <arg name="fleet" doc="fleet YAML (names and spawn poses)"/>
  <arg name="machine" default="$(arg name)" doc="the machine (declared by fleet.launch) the robot's nodes run on"/>
  <arg name="cruise_vel_x" default="1.0"/>
  <arg name="localization" default="amcl" doc="amcl, or truth (the simulator's NAME/odom is then placed in map)"/>

  <group ns="$(arg name)">
    <node if="$(eval localization == 'amcl')" machine="$(arg machine)" pkg="semantic_amcl" type="amcl" name="amcl"
          output="screen" respawn="true" respawn_delay="1">
      <rosparam command="load" file="$(find semantic_amcl)/config/amcl.yaml"/>
      <param name="fleet" value="$(arg fleet)"/>
      <param name="odom_frame_id" value="$(arg name)/odom"/>
      <param name="base_frame_id" value="$(arg name)/base_link"/>
      <rosparam param="laser_transparent_classes">[glass]</rosparam>
      <remap from="semantic_map" to="/semantic_map"/>
    </node>
    <node machine="$(arg machine)" pkg="birs_planner" type="waypoint_follower" name="waypoint_follower"
          output="screen" respawn="true" respawn_delay="1">
      <param name="cruise_vel_x" value="$(arg cruise_vel_x)"/>
      <remap from="semantic_map" to="/semantic_map"/>
      <remap from="merged_map" to="/merged_map"/>
    </node>
  </group>
</launch>
