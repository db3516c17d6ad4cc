"""birs_planner core library (pure Python, no rospy)."""
