# The BIM grid: occupancy plus a material class per cell, same layout as nav_msgs/OccupancyGrid
# (row-major, origin at cell (0,0)).
std_msgs/Header header
nav_msgs/MapMetaData info
int8[] occupancy       # 0 free, 100 occupied, -1 unknown
uint8[] classes        # index into class_names
string[] class_names   # e.g. ["free", "concrete", "drywall", "glass", "door", "furniture", "other"]
string storey         # the storey this grid is of (its name)
