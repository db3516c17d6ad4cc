<launch>
  <!-- BIRS full stack on a building:
         roslaunch launch/birs.launch [building:=FILE] [x:= y:= yaw:=] [anchors:=YAML] [obstacles:=YAML]
                                      [storey:=NAME] [sim:=true] [rviz:=false] [localization:=amcl|truth]
                                      [now:=YYYY-MM-DD]
       map server, planner server, waypoint follower, semantic AMCL, map merger, UWB locator and,
       with sim:=true (default), the jackal_sim2d digital twin on sim time. -->
  <arg name="building" default="$(find birs_planner)/data/sample_floor.ifc" doc="IFC file or .birs.xml database"/>
  <arg name="storey" default="" doc="the storey the robot is on (name or GlobalId); '' = the one with the most rooms"/>
  <arg name="site" default="" doc="site file (YAML): lifts and hoists the model lacks (birs_planner.bim.site_file)"/>
  <arg name="database" default="" doc="BIRS database (default $ROS_HOME/birs/NAME.birs.xml)"/>
  <arg name="reset_database" default="false"/>
  <arg name="now" default="" doc="fixed ISO scenario date: the base of scan ages and of every date written to the database (default: wall clock)"/>
  <arg name="x" default="2.0"/>
  <arg name="y" default="15.0"/>
  <arg name="yaw" default="0.0"/>
  <arg name="anchors" default="$(find jackal_sim2d)/config/anchors_sample.yaml" doc="UWB anchors (simulated positions; the locator reads only ids, names, heights)"/>
  <arg name="obstacles" default="" doc="extra obstacles not in the BIM (YAML), simulated"/>
  <arg name="sim" default="true"/>
  <arg name="use_sim_time" default="$(arg sim)"/>
  <arg name="real_time_factor" default="1.0"/>
  <arg name="localization" default="amcl" doc="amcl (semantic AMCL) or truth (the simulator's true map->odom)"/>
  <arg name="rviz" default="false"/>
  <arg name="cruise_vel_x" default="1.0"/>
  <arg name="survey_lane_spacing" default="2.0" doc="UWB survey: metres between lanes"/>
  <arg name="gui" default="false" doc="operator web GUI on http://localhost:gui_port/"/>
  <arg name="gui_port" default="8080"/>
  <arg name="gui_host" default="127.0.0.1" doc="0.0.0.0 to serve a tablet on the robot's network (the API then needs the token the node prints)"/>

  <!-- every node is single-threaded numpy: OpenBLAS's per-core thread pool only costs CPU at each
       start (about 0.1 s per node) and competes with the other nodes for the robot's few cores -->
  <env name="OPENBLAS_NUM_THREADS" value="1"/>
  <!-- map-sized numpy arrays come and go (costmaps, merged maps, snapshots): a fixed mmap
       threshold gives each back to the system when freed, where glibc's adaptive one soon keeps
       arrays under 32 MB on its heap and the nodes' memory only grows -->
  <env name="MALLOC_MMAP_THRESHOLD_" value="1048576"/>

  <param name="use_sim_time" value="$(arg use_sim_time)"/>
  <!-- the base of every date a node writes (birs_planner.planning.clock); each node may override it with ~now -->
  <param name="now" value="$(arg now)"/>

  <include file="$(find birs_planner)/launch/planner.launch">
    <arg name="building" value="$(arg building)"/>
    <arg name="database" value="$(arg database)"/>
    <arg name="reset_database" value="$(arg reset_database)"/>
    <arg name="now" value="$(arg now)"/>
    <arg name="cruise_vel_x" value="$(arg cruise_vel_x)"/>
    <arg name="storey" value="$(arg storey)"/>
    <arg name="site" value="$(arg site)"/>
  </include>

  <include if="$(arg sim)" file="$(find jackal_sim2d)/launch/sim.launch">
    <arg name="building" value="$(arg building)"/>
    <arg name="x" value="$(arg x)"/>
    <arg name="y" value="$(arg y)"/>
    <arg name="yaw" value="$(arg yaw)"/>
    <arg name="anchors" value="$(arg anchors)"/>
    <arg name="obstacles" value="$(arg obstacles)"/>
    <arg name="real_time_factor" value="$(arg real_time_factor)"/>
    <arg name="publish_map_to_odom" value="$(eval localization == 'truth')"/>
  </include>

  <include if="$(eval localization == 'amcl')" file="$(find semantic_amcl)/launch/amcl.launch">
    <arg name="initial_pose_x" value="$(arg x)"/>
    <arg name="initial_pose_y" value="$(arg y)"/>
    <arg name="initial_pose_a" value="$(arg yaw)"/>
  </include>

  <arg name="merger_params" default="" doc="extra merger parameters (YAML), loaded after bim_map_merge/config/merger.yaml"/>
  <include file="$(find bim_map_merge)/launch/merger.launch">
    <arg name="params" value="$(arg merger_params)"/>
  </include>

  <include file="$(find uwb_equipment)/launch/locator.launch">
    <arg name="anchors" value="$(arg anchors)"/>
    <arg name="survey_lane_spacing" value="$(arg survey_lane_spacing)"/>
  </include>

  <include if="$(arg gui)" file="$(find birs_planner)/launch/operator_gui.launch">
    <arg name="host" value="$(arg gui_host)"/>
    <arg name="port" value="$(arg gui_port)"/>
    <arg name="now" value="$(arg now)"/>
  </include>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find birs_planner)/../../rviz/birs.rviz"/>
</launch>
