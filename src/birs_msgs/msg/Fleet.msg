# Every robot the planner server has heard from (latched on /birs/fleet).
std_msgs/Header header
birs_msgs/RobotStatus[] robots
string[] reservations            # "LINK ROBOT": each narrow passage held and by whom
