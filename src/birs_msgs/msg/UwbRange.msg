# One UWB two-way-ranging measurement between the robot's tag and an anchor.
std_msgs/Header header     # frame_id: the robot's tag frame (e.g. "uwb_tag")
string anchor_id
float64 range              # metres, tag to anchor (3-D)
float64 range_stddev       # metres, sensor's nominal standard deviation
