"""Uniform distribution over a map's free space (Beluga's ``uniform_free_space_grid_distribution``).

A pose is a uniformly chosen free cell, a uniform position inside it and a uniform heading.
Used for global localisation and for augmented MCL's random particles. ROS amcl draws the
centres of free cells; the offset inside the cell avoids stacking particles on a lattice.
"""
import math

import numpy as np


class FreeSpaceError(ValueError):
    """The map has no free cell to put a particle in."""


class FreeSpaceSampler:
    def __init__(self, grid, free_mask=None):
        mask = grid.free_mask() if free_mask is None else np.asarray(free_mask, dtype=bool)
        self.mask = np.ascontiguousarray(mask)
        # flat indices of the free cells, int32 while they fit: 4 bytes a free cell, where two
        # int64 (row, col) arrays took 16 (180 MB on a 12 M cell floor)
        flat = np.flatnonzero(self.mask)
        self.cells = flat.astype(np.int32) if self.mask.size < 2 ** 31 else flat
        self.width = self.mask.shape[1]
        self.resolution = float(grid.resolution)
        self.origin = (float(grid.origin[0]), float(grid.origin[1]))

    def contains(self, x, y):
        """Bool array: world points (x, y) in a free cell (False outside the map)."""
        with np.errstate(invalid="ignore"):
            col = np.floor((np.asarray(x, dtype=np.float64) - self.origin[0]) / self.resolution)
            row = np.floor((np.asarray(y, dtype=np.float64) - self.origin[1]) / self.resolution)
            H, W = self.mask.shape
            inside = (col >= 0) & (col < W) & (row >= 0) & (row < H)
        flat = np.where(inside, row * W + col, 0).astype(np.int64)
        return inside & self.mask.ravel().take(flat)

    def __len__(self):
        return int(self.cells.size)

    def sample(self, n, rng):
        """(n, 3) poses uniform over free space; raises FreeSpaceError on a map without free cells."""
        if self.cells.size == 0:
            raise FreeSpaceError("the map has no free cells to spread particles over")
        k = rng.integers(0, self.cells.size, n)
        rows, cols = np.divmod(self.cells[k].astype(np.int64), self.width)
        out = np.empty((n, 3))
        out[:, 0] = self.origin[0] + (cols + rng.random(n)) * self.resolution
        out[:, 1] = self.origin[1] + (rows + rng.random(n)) * self.resolution
        out[:, 2] = rng.uniform(-math.pi, math.pi, n)
        return out
