"""semantic_amcl core library (pure Python, no rospy)."""
