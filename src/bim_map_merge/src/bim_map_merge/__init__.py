"""bim_map_merge core library (pure Python, no rospy)."""
