"""Laser coverage per room: the fraction of a room's free area the lidar has observed.

    areas = coverage.room_areas(prior_grid, building.rooms_on(storey))
    for room_id, mission, total in coverage.room_coverage(merged, areas, since=mission_start):
        ...

A room's free area is the cells of the BIM grid inside its footprint that the BIM has free
(walls, furniture and unknown cells are not floor the robot can scan). A cell is observed when a
beam within the lidar's range (the merger's ``max_range``) hit it or crossed it, as the merged
map counts it (MergedMap.observed_at): "during a mission" is observed at or after its start,
"in total" since the merge started (kept across a merger respawn by its snapshot).
"""
from dataclasses import dataclass

import numpy as np

from birs_planner.grid.rasterize import room_floor


@dataclass(frozen=True)
class RoomArea:
    """The free cells of one room: ``mask`` over the window starting at (row0, col0)."""

    room_id: str
    row0: int
    col0: int
    mask: np.ndarray  #: (h, w) bool

    @property
    def cells(self):
        return int(np.count_nonzero(self.mask))

    def window(self, array):
        h, w = self.mask.shape
        return array[self.row0:self.row0 + h, self.col0:self.col0 + w]


def room_areas(grid, rooms):
    """RoomArea of each room (bim.Room) with free cells on ``grid`` (birs_planner.grid.gridmap.GridMap),
    in the order given; a room without any (off the map, or all wall) has no coverage to measure."""
    areas = []
    for room in rooms:
        floor = room_floor(grid, room)
        if floor is not None and floor[2].any():
            areas.append(RoomArea(room.id, *floor))
    return areas


def room_coverage(merged, areas, since=None):
    """[(room_id, mission, total)] for each area: the fractions (0-1) of its free cells observed
    at or after time ``since`` (s, the scans' clock; None: mission = total) and ever."""
    threshold = merged.observed_since_threshold(since)
    result = []
    for area in areas:
        seen = area.window(merged.observed_at)[area.mask]
        total = np.count_nonzero(seen >= 0) / area.cells
        mission = np.count_nonzero(seen >= threshold) / area.cells
        result.append((area.room_id, float(mission), float(total)))
    return result
