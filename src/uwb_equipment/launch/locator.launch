<!-- The UWB equipment locator: listens to /uwb/ranges, locates and registers each anchor.
     roslaunch uwb_equipment locator.launch [anchors:=anchors.yaml] [min_positions:=70] [loss:=soft_l1]
       [robots:="jackal1 jackal2"]
     anchors: the simulator's anchor file; only the ids, names, heights (z) and storeys are read.
     robots: a fleet; each robot's /NAME/uwb/ranges is heard and its surveys drive /NAME/move_base.
     Survey a room: rosservice call /locator/start_survey "{room: M104, positions: 70}"
       (a fleet: "{room: M104, positions: 70, robot: jackal1}") -->
<launch>
  <arg name="anchors" default=""/>
  <arg name="default_anchor_z" default="1.75"/>
  <arg name="min_positions" default="70"/>
  <arg name="loss" default="soft_l1"/>
  <arg name="survey_lane_spacing" default="2.0" doc="metres between the lanes of a survey path"/>
  <arg name="robots" default="" doc="robot names, e.g. 'jackal1 jackal2'; empty = a lone robot on /uwb/ranges"/>

  <node pkg="uwb_equipment" type="locator" name="locator" output="screen" respawn="true" respawn_delay="1">
    <param name="anchors" value="$(arg anchors)"/>
    <param name="default_anchor_z" value="$(arg default_anchor_z)"/>
    <param name="min_positions" value="$(arg min_positions)"/>
    <param name="loss" value="$(arg loss)"/>
    <param name="survey_lane_spacing" value="$(arg survey_lane_spacing)"/>
    <!-- str: roslaunch would read a value such as "true" as a bool -->
    <param name="robots" type="str" value="$(arg robots)"/>
  </node>
</launch>
