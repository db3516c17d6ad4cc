# A robot waits at a lift for a person (no lift interface on the site): on /birs/lift_requests
# (latched). The operator page asks the supervisor and confirms with <robot ns>/confirm_lift.
std_msgs/Header header
string robot
string lift                     # Transition id
string lift_name
string from_storey
string to_storey
geometry_msgs/Point position
bool active                     # false: the request is over (confirmed, cancelled)
string message                  # "robot at lift L1, take it to Level 2"
