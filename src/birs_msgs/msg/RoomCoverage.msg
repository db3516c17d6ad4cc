# Laser coverage of one room (bim_map_merge.coverage): fractions (0-1) of its free area the lidar
# observed (a beam within range hit or crossed the cell).
string room_id                   # IFC GlobalId
float64 mission                  # during the mission (since GetRoomCoverage's `since`)
float64 total                    # since the merge started
