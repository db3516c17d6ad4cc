# One robot of the fleet as its waypoint follower sees it (published on /birs/robot_status).
std_msgs/Header header           # stamp = when; frame_id = the map frame
string robot                     # its name (its namespace, e.g. "jackal1")
geometry_msgs/Pose2D pose        # map frame; x = y = NaN while it has no pose
string room_id                   # the room it is in ("" = none or unknown)
string state                     # "idle", "driving", "waiting" (for a passage another robot holds) or "stopped"
string detail                    # e.g. "waiting for D01 (held by jackal2)"
string goal_room                 # the room its mission goes to ("" = none)
string[] route_links             # doors / passages its active route still has to cross, in order
string[] route_rooms             # rooms its active route still has to cross, in order
string holding                   # the narrow passage it has reserved ("" = none)
