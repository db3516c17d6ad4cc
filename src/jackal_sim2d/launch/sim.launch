<!-- The BIRS digital twin: a simulated Jackal in the BIM building, on sim time.
     roslaunch jackal_sim2d sim.launch [building:=...] [x:= y:= yaw:=] [anchors:=...] [obstacles:=...]
       [closed_doors:="D01 D05" | all] [storey:=NAME] [real_time_factor:=3] [publish_map_to_odom:=true] [seed:=0]
       [robots:=FLEET.yaml]  (several robots, each under its name: see the simulator node's docstring)
       [lift_ride_time:=6.0]  (s of sim time a ride of the simulated lift /birs/lift takes)
     Every other simulator parameter (python3 -m jackal_sim2d.config lists them) can be set
     from a YAML file with params:=path. -->
<launch>
  <arg name="building" default="$(find birs_planner)/data/sample_floor.ifc"/>
  <arg name="x" default="2.0"/>
  <arg name="y" default="15.0"/>
  <arg name="yaw" default="0.0"/>
  <arg name="anchors" default="$(find jackal_sim2d)/config/anchors_sample.yaml"/>
  <arg name="obstacles" default=""/>
  <arg name="robots" default="" doc="fleet YAML ({name, x, y, yaw} each, e.g. config/robots_sample.yaml); '' = one robot at x y yaw"/>
  <arg name="robot_names" default="" doc="with robots: spawn only these ('jackal1 jackal2'); '' = all of the file"/>
  <arg name="closed_doors" default=""/>
  <arg name="storey" default="" doc="storey to drive on; '' = the shared storey parameter, else the one with most rooms"/>
  <arg name="real_time_factor" default="1.0"/>
  <arg name="publish_map_to_odom" default="false"/>
  <arg name="seed" default="0"/>
  <arg name="lift_ride_time" default="6.0" doc="s of sim time a ride of the simulated lift (/birs/lift) takes"/>
  <arg name="params" default=""/>

  <param name="use_sim_time" value="true"/>

  <node pkg="jackal_sim2d" type="simulator" name="simulator" output="screen" required="true">
    <rosparam if="$(eval params != '')" command="load" file="$(arg params)"/>
    <param name="building" value="$(arg building)"/>
    <param name="x" value="$(arg x)"/>
    <param name="y" value="$(arg y)"/>
    <param name="yaw" value="$(arg yaw)"/>
    <param name="anchors" value="$(arg anchors)"/>
    <param name="obstacles" value="$(arg obstacles)"/>
    <param name="robots" value="$(arg robots)"/>
    <param name="robot_names" type="str" value="$(arg robot_names)"/>
    <param name="closed_doors" type="str" value="$(arg closed_doors)"/>
    <param name="storey" type="str" value="$(arg storey)"/>
    <param name="real_time_factor" value="$(arg real_time_factor)"/>
    <param name="publish_map_to_odom" value="$(arg publish_map_to_odom)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="lift_ride_time" value="$(arg lift_ride_time)"/>
  </node>
</launch>
