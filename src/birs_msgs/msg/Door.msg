# A door (IfcDoor): a hyperedge joining two rooms, one direction each way.
string id                            # IFC GlobalId
string name
string storey
geometry_msgs/Point center           # map frame, metres (z = bottom of the door)
geometry_msgs/Vector3 swing_direction  # +Y axis of the door placement in the map frame: points into swing_room_id
string operation_type                # IfcDoorTypeOperationEnum, e.g. SINGLE_SWING_LEFT, SLIDING_TO_LEFT
bool has_swing                       # false for sliding/folding/revolving doors and plain openings
float64 width                        # metres (0 if unknown)
string back_room_id                  # room on the -Y side; "outside" when none
string swing_room_id                 # room on the +Y side, the leaf swings into it; "outside" when none
