# A door-less passage between two rooms of one storey: a hyperedge like a door, weighed w_opening.
# Kinds (a string constant takes the rest of its line, so the comments stand above):
#   opening: an IfcOpeningElement in a wall, filled by nothing
#   virtual: a virtual space boundary (IfcVirtualElement, VIRTUAL IfcRelSpaceBoundary)
#   open_boundary: two footprints sharing a stretch that is free at lidar height
string OPENING=opening
string VIRTUAL=virtual
string OPEN_BOUNDARY=open_boundary
string id                           # IFC GlobalId it comes from, or a derived "open-..." id
string name
string kind                         # one of the constants above
string storey
geometry_msgs/Point center          # the waypoint between the two rooms, map frame
geometry_msgs/Vector3 normal        # unit vector across the passage, from room_a_id to room_b_id
float64 width                       # free width along the boundary, metres
string room_a_id
string room_b_id
