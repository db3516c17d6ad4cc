<launch>
  <!-- The operator web GUI: open http://localhost:PORT/ (host 0.0.0.0 serves the robot's network).
       Needs the stack (planner.launch or launch/birs.launch) for data; without it the page says
       "stack not running". -->
  <arg name="host" default="127.0.0.1" doc="interface to listen on; 0.0.0.0 for a tablet on the robot's network (the API then needs the token the node prints, kept in $ROS_HOME/operator_gui.token)"/>
  <arg name="port" default="8080" doc="0 = any free port (the node sets ~url)"/>
  <arg name="now" default="" doc="fixed ISO date for scan ages, as given to the planner server"/>
  <arg name="robots" default="" doc="a fleet: the robots' names (namespaces), e.g. 'jackal1 jackal2'; empty = a lone robot"/>
  <node pkg="birs_planner" type="operator_gui" name="operator_gui" output="screen" respawn="true" respawn_delay="1">
    <param name="host" value="$(arg host)"/>
    <param name="port" value="$(arg port)"/>
    <param name="now" value="$(arg now)"/>
    <param name="robots" type="str" value="$(arg robots)"/>
  </node>
</launch>
