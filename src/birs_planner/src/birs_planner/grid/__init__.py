"""Rasters of the building: the occupancy + material-class grid (grid.gridmap), rasterising the
model into it (grid.rasterize), and the binary morphology the map tools share (grid.morphology)."""
