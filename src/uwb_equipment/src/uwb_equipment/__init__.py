"""uwb_equipment core library (pure Python, no rospy)."""
