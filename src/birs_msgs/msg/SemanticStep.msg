# One step of a semantic route: a room, or a door or door-less passage crossed between two rooms.
uint8 ROOM=0
uint8 DOOR=1
uint8 PASSAGE=2              # a door-less passage (birs_msgs/Passage)
uint8 LIFT=3                 # a lift ride (or a passable ramp) to another storey: id = its Transition id
uint8 kind
string id                    # GlobalId of the room or door, id of the passage
string name                  # display name (LongName when present)
geometry_msgs/Point position # room, door or passage centre, map frame
float64 weight               # W_V of the room, W_E of the door/passage in this direction of travel, w_lift of a lift
bool pushed                  # doors only: true when the door is pushed in this direction
string passage_kind          # passages only: opening, virtual or open_boundary
string storey                # the storey of the room / door / passage; a lift step: the storey it arrives on
