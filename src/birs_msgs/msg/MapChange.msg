# A difference between what the robot scanned and what the BIM says.
uint8 NEW_OBSTACLE=0        # occupied where the BIM says free
uint8 MISSING_ELEMENT=1     # free where the BIM says occupied
string id
uint8 kind
geometry_msgs/Point center  # map frame, metres
geometry_msgs/Vector3 size  # bounding box extent, metres
string room_id              # room containing the centre ("" if none)
uint32 cells
time first_seen
time last_seen
string[] seen_by            # the robots whose scans observed it (fleet); empty = unnamed
