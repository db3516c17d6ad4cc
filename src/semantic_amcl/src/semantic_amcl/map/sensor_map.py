"""The map as one sensor sees it: which cells stop its beams.

A cell stops a beam when it is occupied *and* its material class is detectable by the
sensor. A lidar sees concrete, drywall, doors and furniture but not glass (the paper,
section "Probabilistic map merging with semantic data": "the algorithm only returns if the
occupied cell also belongs to a class that can be detected by the sensor"). The same map
with no transparent class is the class-blind baseline, i.e. what ROS amcl does.

Conventions shared by every ray caster, the likelihood field and the tests:

* occupied = ``occupancy >= occupied_threshold`` (50: map_server trinary maps hold 100);
  unknown (-1) cells do not stop beams (ROS amcl stops at unknown cells; our BIM maps are
  unknown only outside the building, where a real beam would find nothing to hit);
* cells outside the grid do not stop beams: a beam that leaves the grid reads max range.
"""
from dataclasses import dataclass, field
import hashlib
from typing import Tuple

import numpy as np

#: ROS param ``laser_transparent_classes`` default: a lidar sees through glass.
DEFAULT_TRANSPARENT_CLASSES = ("glass",)
#: Occupancy (percent) from which a cell is an obstacle.
OCCUPIED_THRESHOLD = 50


@dataclass(eq=False)
class SensorMap:
    """A :class:`birs_planner.grid.gridmap.GridMap` seen through one sensor's detectable classes.

    Build with :meth:`from_grid`; ``blocking`` is the (H, W) bool mask of cells that stop a
    beam, row 0 at the map origin like the grid."""

    grid: object  #: the GridMap
    transparent_classes: Tuple[str, ...]  #: class names the sensor sees through (sorted)
    blocking: np.ndarray  #: (H, W) bool: occupied and of a detectable class
    missing_classes: Tuple[str, ...] = ()  #: transparent names the grid does not have (warn about these)
    occupied_threshold: int = OCCUPIED_THRESHOLD
    key: str = field(default="")  #: content hash of everything the blocking mask depends on

    @classmethod
    def from_grid(cls, grid, transparent_classes=DEFAULT_TRANSPARENT_CLASSES, occupied_threshold=OCCUPIED_THRESHOLD):
        names = tuple(sorted({str(n).strip() for n in transparent_classes if str(n).strip()}))
        missing = tuple(n for n in names if n not in grid.class_names)
        blocking = grid.blocking_mask(names, occupied_threshold)
        h = hashlib.sha1(grid.digest().encode())
        h.update(("|".join(names) + f"|occ>={int(occupied_threshold)}").encode())
        return cls(grid, names, np.ascontiguousarray(blocking), missing, int(occupied_threshold), h.hexdigest())

    @classmethod
    def class_blind(cls, grid, occupied_threshold=OCCUPIED_THRESHOLD):
        """Every occupied cell stops beams (ROS amcl's view of the map)."""
        return cls.from_grid(grid, (), occupied_threshold)

    # -- geometry shortcuts -------------------------------------------------------------------
    @property
    def resolution(self):
        return self.grid.resolution

    @property
    def origin(self):
        return self.grid.origin

    @property
    def shape(self):
        return self.blocking.shape

    @property
    def is_class_blind(self):
        return not self.transparent_classes or self.transparent_classes == self.missing_classes

    def to_grid_units(self, x, y):
        """World metres -> continuous grid coordinates (col, row units; cell (i, j) spans [i, i+1))."""
        return ((np.asarray(x, dtype=np.float64) - self.origin[0]) / self.resolution,
                (np.asarray(y, dtype=np.float64) - self.origin[1]) / self.resolution)

    def describe(self):
        seen = "class-blind" if self.is_class_blind else "transparent: " + ", ".join(self.transparent_classes)
        return f"{self.shape[1]} x {self.shape[0]} cells at {self.resolution} m, {int(self.blocking.sum())} blocking ({seen})"
