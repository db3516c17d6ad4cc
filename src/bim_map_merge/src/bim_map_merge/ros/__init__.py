"""The merger node's ROS wiring that is more than a few lines (rospy here only, as in
birs_planner.ros): each robot's mission topics (ros.mission_topics), the planner server's
services (ros.planner_client), the scan counts on /diagnostics (ros.diagnostics). The decisions
are in the package's ROS-free modules."""
