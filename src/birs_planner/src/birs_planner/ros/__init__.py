"""The only modules of birs_planner that know ROS: message conversions (ros.convert), waiting for
latched topics and services (ros.wait), action-server helpers (ros.action)."""
