# One NavigateToRoom goal or survey, as the mission recorder saw it (birs_planner.planning.mission).
string id
string robot                     # the robot that drove it (fleet); empty = the only robot
string kind                      # "navigate" or "survey"
string goal                      # the room asked for
string outcome                   # "succeeded", "failed" or "aborted"
string message
string started                   # ISO 8601 UTC
string ended
float64 distance_m               # driven, from the localized pose
birs_msgs/RoomVisit[] visits     # rooms the robot was in, in order
birs_msgs/RoomCoverage[] coverage  # rooms the lidar saw during the mission
# Localization quality, metres; -1 = not measured: AMCL's largest position standard deviation
# (mean and worst over the mission) and, in simulation, the error against the true pose.
float64 position_std_mean
float64 position_std_max
float64 error_mean
float64 error_max
