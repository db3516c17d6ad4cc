# A piece of equipment located on site (UWB tag) or known from the model.
string id                  # tag / anchor id, e.g. "id34"
string name
string room_id             # GlobalId of the room containing it ("" if none)
string storey              # the storey it was located on ("" = the stack's active storey)
geometry_msgs/Point position   # map frame, metres
float64[4] covariance_xy   # 2x2 row-major position covariance, m^2
uint32 n_ranges            # number of ranges used by the estimate (0 if not measured)
string quality             # "good" / "fair" / "poor": largest position sd <= 0.10 m / <= 0.30 m / beyond; "" if not measured
string source              # "uwb", "ifc" or "manual"
string[] robots            # the robots whose ranges located it (fleet); empty = unnamed
time stamp                 # when it was located: ROS time on /equipment and in register_equipment;
                           # the database date (birs_planner.planning.clock) in get_building
