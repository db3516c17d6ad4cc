"""jackal_sim2d core library (pure Python, no rospy)."""
