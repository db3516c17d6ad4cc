# A room (IfcSpace) of the building model, with the site knowledge the planner weighs.
string id                        # IFC GlobalId
string name                      # IfcSpace Name (short code, e.g. "S1")
string long_name                 # IfcSpace LongName (e.g. "CORRIDOR SUD 1")
string storey                    # name of the IfcBuildingStorey
geometry_msgs/Point center       # map frame, metres; always inside the footprint
float64 area_m2                  # from the quantity set, else from the footprint
geometry_msgs/Polygon footprint  # map frame, metres, counter-clockwise
string[] wall_ids                # GlobalIds of the walls bounding the room
string[] wall_materials          # distinct material names of those walls
bool has_curtain_wall            # bounded by a curtain wall / glass wall (invisible to lidar)
string last_scan                 # ISO 8601 (UTC); empty = never scanned
string last_scan_by              # the robot whose visit set last_scan; empty = unnamed or never
string hazard_level              # "none", "low" or "high"
string construction_activity     # free text, empty = none
string[] equipment_ids           # equipment registered in this room
float64 coverage                 # fraction (0-1) of its free area the lidar observed over all missions; -1 = never measured
