<launch>
  <!-- BIRS with a fleet: roslaunch launch/fleet.launch [robots:=2] [fleet:=FLEET.yaml] [sim:=true]
         [building:=FILE] [storey:=NAME] [obstacles:=YAML] [anchors:=YAML] [now:=YYYY-MM-DD]
         [gui:=true] [jackalK_address:=HOST] [server_address:=HOST] [env_loader:=SCRIPT]
       Shared, on the site server (machine "site_server"): map server, planner server (one
       database, writes tagged with the robot), map merger (every robot's scans into one merged
       map), UWB locator (every robot's ranges), the simulator (sim:=true: all robots in one
       world) and the operator GUI. Per robot, on its own computer (machine NAME), under its
       namespace: semantic AMCL and the waypoint follower (launch/robot.launch).
       robots:=N runs the first N robots of the fleet file (1 to 4; add slots below for more):
       their names here (jackal1..jackal4 by default) must be listed in it with spawn poses.
       Multi-machine: see the README's fleet section (ROS_MASTER_URI / ROS_IP on the private
       link; every address below defaults to localhost, i.e. one computer). -->
  <arg name="robots" default="2" doc="how many robots: the first N slots (1 to 4)"/>
  <arg name="fleet" default="$(find birs_planner)/../../launch/fleet/fleet_sample.yaml" doc="fleet YAML: names and spawn poses"/>
  <arg name="robot1" default="jackal1"/>
  <arg name="robot2" default="jackal2"/>
  <arg name="robot3" default="jackal3"/>
  <arg name="robot4" default="jackal4"/>
  <arg name="names" default="$(eval ' '.join([robot1, robot2, robot3, robot4][:int(robots)]))" doc="(derived: do not set)"/>
  <arg name="building" default="$(find birs_planner)/data/sample_floor.ifc"/>
  <arg name="storey" default=""/>
  <arg name="site" default="" doc="site file (YAML): lifts and hoists the model lacks (birs_planner.bim.site_file)"/>
  <arg name="database" default=""/>
  <arg name="reset_database" default="false"/>
  <arg name="now" default=""/>
  <arg name="sim" default="true"/>
  <arg name="real_time_factor" default="1.0"/>
  <arg name="anchors" default="$(find jackal_sim2d)/config/anchors_sample.yaml"/>
  <arg name="obstacles" default=""/>
  <arg name="localization" default="amcl" doc="amcl, or truth (simulation only)"/>
  <arg name="locator" default="true" doc="run the UWB locator"/>
  <arg name="gui" default="false"/>
  <arg name="gui_port" default="8080"/>
  <arg name="gui_host" default="127.0.0.1"/>
  <arg name="cruise_vel_x" default="1.0"/>
  <arg name="merger_params" default=""/>
  <!-- where each part runs: one computer by default -->
  <arg name="server_address" default="localhost"/>
  <arg name="jackal1_address" default="localhost"/>
  <arg name="jackal2_address" default="localhost"/>
  <arg name="jackal3_address" default="localhost"/>
  <arg name="jackal4_address" default="localhost"/>
  <arg name="env_loader" default="$(find birs_planner)/../../tools/fleet_env.sh" doc="run on each remote computer before a node: sources its BIRS workspace"/>
  <arg name="user" default="$(optenv USER root)" doc="ssh user on the robots' computers"/>

  <env name="OPENBLAS_NUM_THREADS" value="1"/>
  <env name="MALLOC_MMAP_THRESHOLD_" value="1048576"/>
  <param name="use_sim_time" value="$(arg sim)"/>
  <param name="now" value="$(arg now)"/>

  <machine name="site_server" address="$(arg server_address)" env-loader="$(arg env_loader)" user="$(arg user)" default="true"/>
  <machine name="$(arg robot1)" address="$(arg jackal1_address)" env-loader="$(arg env_loader)" user="$(arg user)"/>
  <machine name="$(arg robot2)" address="$(arg jackal2_address)" env-loader="$(arg env_loader)" user="$(arg user)"/>
  <machine name="$(arg robot3)" address="$(arg jackal3_address)" env-loader="$(arg env_loader)" user="$(arg user)"/>
  <machine name="$(arg robot4)" address="$(arg jackal4_address)" env-loader="$(arg env_loader)" user="$(arg user)"/>

  <!-- site server -->
  <include file="$(find birs_planner)/launch/planner.launch">
    <arg name="building" value="$(arg building)"/>
    <arg name="database" value="$(arg database)"/>
    <arg name="reset_database" value="$(arg reset_database)"/>
    <arg name="now" value="$(arg now)"/>
    <arg name="storey" value="$(arg storey)"/>
    <arg name="site" value="$(arg site)"/>
    <arg name="follower" value="false"/>
    <arg name="campaign_robots" value="$(eval str(names.split()))"/>
  </include>
  <include if="$(arg sim)" file="$(find jackal_sim2d)/launch/sim.launch">
    <arg name="building" value="$(arg building)"/>
    <arg name="anchors" value="$(arg anchors)"/>
    <arg name="obstacles" value="$(arg obstacles)"/>
    <arg name="robots" value="$(arg fleet)"/>
    <arg name="robot_names" value="$(arg names)"/>
    <arg name="real_time_factor" value="$(arg real_time_factor)"/>
    <arg name="publish_map_to_odom" value="$(eval localization == 'truth')"/>
  </include>
  <include file="$(find bim_map_merge)/launch/merger.launch">
    <arg name="params" value="$(arg merger_params)"/>
    <arg name="robots" value="$(arg names)"/>
  </include>
  <include if="$(arg locator)" file="$(find uwb_equipment)/launch/locator.launch">
    <arg name="anchors" value="$(arg anchors)"/>
    <arg name="robots" value="$(arg names)"/>
  </include>
  <include if="$(arg gui)" file="$(find birs_planner)/launch/operator_gui.launch">
    <arg name="host" value="$(arg gui_host)"/>
    <arg name="port" value="$(arg gui_port)"/>
    <arg name="now" value="$(arg now)"/>
    <arg name="robots" value="$(arg names)"/>
  </include>

  <!-- the robots -->
  <include if="$(eval int(robots) >= 1)" file="$(find birs_planner)/../../launch/robot.launch">
    <arg name="name" value="$(arg robot1)"/>
    <arg name="fleet" value="$(arg fleet)"/>
    <arg name="cruise_vel_x" value="$(arg cruise_vel_x)"/>
    <arg name="localization" value="$(arg localization)"/>
  </include>
  <include if="$(eval int(robots) >= 2)" file="$(find birs_planner)/../../launch/robot.launch">
    <arg name="name" value="$(arg robot2)"/>
    <arg name="fleet" value="$(arg fleet)"/>
    <arg name="cruise_vel_x" value="$(arg cruise_vel_x)"/>
    <arg name="localization" value="$(arg localization)"/>
  </include>
  <include if="$(eval int(robots) >= 3)" file="$(find birs_planner)/../../launch/robot.launch">
    <arg name="name" value="$(arg robot3)"/>
    <arg name="fleet" value="$(arg fleet)"/>
    <arg name="cruise_vel_x" value="$(arg cruise_vel_x)"/>
    <arg name="localization" value="$(arg localization)"/>
  </include>
  <include if="$(eval int(robots) >= 4)" file="$(find birs_planner)/../../launch/robot.launch">
    <arg name="name" value="$(arg robot4)"/>
    <arg name="fleet" value="$(arg fleet)"/>
    <arg name="cruise_vel_x" value="$(arg cruise_vel_x)"/>
    <arg name="localization" value="$(arg localization)"/>
  </include>
</launch>
