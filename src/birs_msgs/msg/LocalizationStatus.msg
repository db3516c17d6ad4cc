# Semantic AMCL's health, once per scan it processed (topic amcl_status): how late it runs under
# load and how sure it is. The waypoint follower and the merger act on it.
Header header              # stamp: the scan's; frame_id: the global frame
bool updated               # the filter ran on this scan (the robot had moved enough since the last)
float32 update_duration    # s (wall clock) spent on this scan
float32 waited             # s (ROS time) the scan waited before its processing began
float32 lag                # s (ROS time) from the scan's stamp to the end of its processing
uint32 particles           # particles after this scan
uint32 beams               # beams per scan the time budget allows (<= laser_max_beams)
uint32 particle_cap        # cloud size the time budget allows (<= max_particles)
uint32 clutter_beams       # beams of this update left out as close, unmapped obstacles (laser_clutter_filter)
uint32 late_updates        # updates over ~update_time_budget since the node started
float32 position_std       # m, largest standard deviation of the estimate's position
float32 yaw_std            # rad, standard deviation of its heading
