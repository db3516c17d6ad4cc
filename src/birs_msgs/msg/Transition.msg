# A way between storeys (birs_planner.model.transitions): a lift or hoist, a stair, a ramp.
string id                       # lift1, site:NAME (site file), or the stair's / ramp's GlobalId
string name
string kind                     # lift, stair or ramp
geometry_msgs/Point position    # the spot it joins on each storey it serves, map frame
string[] storeys                # the storeys it serves, lowest first
bool passable                   # can the robot use it (a stair never; a ramp within the slope limit)
string source                   # what it was found from (IfcTransportElement, space 124 ELEV, site file ...)
