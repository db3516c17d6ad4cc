# The storey the stack works on changed (latched on /birs/storey, sent by the map server after the
# new storey's /semantic_map). A localizer re-initialises at pose when has_pose.
std_msgs/Header header                      # stamp: when; frame_id: map frame
string robot                                # the robot that changed storey ("" = a lone robot)
string storey                               # the storey now
string previous                             # the storey before ("" at start-up)
string transition                           # the lift it rode ("" = set_storey: carried, or start-up)
bool has_pose
geometry_msgs/PoseWithCovariance pose       # where the robot is on the new storey
