<launch>
  <!-- Semantic AMCL: roslaunch semantic_amcl amcl.launch [initial_pose_x:= initial_pose_y:= initial_pose_a:=]
         [use_semantic_map:=false (class-blind, on /map)] [laser_model_type:=likelihood_field]
         [transparent_classes:="[glass]" | "[]"] [scan:=scan]
       Expects a map on /semantic_map (birs_planner map_server), scans on /scan and tf odom -> base_link -> laser;
       provides tf map -> odom, /amcl_pose, /particlecloud, services global_localization, request_nomotion_update. -->
  <arg name="initial_pose_x" default="0.0"/>
  <arg name="initial_pose_y" default="0.0"/>
  <arg name="initial_pose_a" default="0.0"/>
  <arg name="initial_cov_xx" default="0.25"/>
  <arg name="initial_cov_yy" default="0.25"/>
  <arg name="initial_cov_aa" default="0.0685"/>
  <arg name="use_semantic_map" default="true"/>
  <arg name="laser_model_type" default="beam"/>
  <arg name="transparent_classes" default="[glass]"/>
  <arg name="scan" default="scan"/>
  <arg name="node_name" default="amcl"/>
  <arg name="seed" default="-1"/>

  <node pkg="semantic_amcl" type="amcl" name="$(arg node_name)" output="screen" respawn="true" respawn_delay="1">
    <rosparam command="load" file="$(find semantic_amcl)/config/amcl.yaml"/>
    <param name="initial_pose_x" value="$(arg initial_pose_x)"/>
    <param name="initial_pose_y" value="$(arg initial_pose_y)"/>
    <param name="initial_pose_a" value="$(arg initial_pose_a)"/>
    <param name="initial_cov_xx" value="$(arg initial_cov_xx)"/>
    <param name="initial_cov_yy" value="$(arg initial_cov_yy)"/>
    <param name="initial_cov_aa" value="$(arg initial_cov_aa)"/>
    <param name="use_semantic_map" value="$(arg use_semantic_map)"/>
    <param name="laser_model_type" value="$(arg laser_model_type)"/>
    <rosparam param="laser_transparent_classes" subst_value="true">$(arg transparent_classes)</rosparam>
    <param name="seed" value="$(arg seed)"/>
    <remap from="scan" to="$(arg scan)"/>
  </node>
</launch>
