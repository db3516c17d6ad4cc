# A door-less passage between two rooms of one storey: a hyperedge like a door, weighed w_opening.
string OPENING=opening              # an IfcOpeningElement in a wall, filled by nothing
string VIRTUAL=virtual              # a virtual space boundary (IfcVirtualElement, VIRTUAL IfcRelSpaceBoundary)
string OPEN_BOUNDARY=open_boundary  # two footprints sharing a stretch that is free at lidar height
string id                           # IFC GlobalId it comes from, or a derived "open-..." id
string name
string kind                         # one of the constants above
string storey
geometry_msgs/Point center          # the waypoint between the two rooms, map frame
geometry_msgs/Vector3 normal        # unit vector across the passage, from room_a_id to room_b_id
float64 width                       # free width along the boundary, metres
string room_a_id
string room_b_id
