# One step of a semantic route: a room, or a door crossed between two rooms.
uint8 ROOM=0
uint8 DOOR=1
uint8 kind
string id                    # GlobalId of the room or door
string name                  # display name (LongName when present)
geometry_msgs/Point position # room centre or door centre, map frame
float64 weight               # W_V of the room, or W_E of the door in this direction of travel
bool pushed                  # doors only: true when the door is pushed in this direction
