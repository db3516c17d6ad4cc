"""The amcl node's ROS wiring that is too long for the node file."""
