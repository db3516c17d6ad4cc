"""The map's pictures for the page: the BIM grid drawn north up, cells coloured by material, as a
PNG overview (shrunk when large) and full-resolution tiles."""
import threading
import urllib.parse

import numpy as np

from birs_planner.common.png import encode_png
from birs_planner.gui.api import RequestError

#: Longest side of the map's overview picture, pixels: what a screen shows whole; larger maps
#: are shrunk to it and sent as TILE_CELLS-square full-resolution tiles as the page zooms in.
OVERVIEW_MAX_PX = 2048
TILE_CELLS = 512


#: RGB of map cells: free, unknown, and occupied cells by material class.
FREE_RGB, UNKNOWN_RGB = (250, 250, 247), (205, 205, 205)
CLASS_RGB = {"concrete": (60, 60, 60), "drywall": (140, 110, 80), "glass": (0, 170, 220), "door": (190, 150, 60),
             "furniture": (150, 150, 170), "other": (100, 100, 100), "free": (40, 40, 40)}


def _cell_codes(occupancy, classes):
    """Per-cell picture code: 0 free, 1 unknown, 2 + class id occupied. A larger code is drawn
    over a smaller one when cells are merged into one pixel (a wall stays visible when shrunk)."""
    codes = np.where(occupancy >= 50, classes.astype(np.uint16) + 2, 0).astype(np.uint16)
    codes[occupancy < 0] = 1
    return codes


def _palette(grid):
    """RGB of each picture code."""
    return np.array([FREE_RGB, UNKNOWN_RGB] + [CLASS_RGB.get(n, CLASS_RGB["other"]) for n in grid.class_names]
                    + [CLASS_RGB["other"]] * 256, dtype=np.uint8)


def map_image(grid, rows=None, cols=None, scale=1):
    """(H, W, 3) uint8 picture of a GridMap (or of the ``rows`` x ``cols`` slices of it), north
    up (row 0 = largest y). ``scale`` > 1 shrinks it: each pixel shows ``scale`` x ``scale``
    cells, the most important one (occupied over unknown over free); the far edges are padded
    with free cells to a whole pixel."""
    rows, cols = rows or slice(None), cols or slice(None)
    codes = _cell_codes(grid.occupancy[rows, cols], grid.classes[rows, cols])
    if scale > 1:
        h, w = codes.shape
        hp, wp = -(-h // scale) * scale, -(-w // scale) * scale
        padded = np.zeros((hp, wp), dtype=codes.dtype)
        padded[:h, :w] = codes
        codes = padded.reshape(hp // scale, scale, wp // scale, scale).max(axis=(1, 3))
    return np.ascontiguousarray(_palette(grid)[codes[::-1]])


class MapPictures:
    """The PNG pictures of one grid, encoded on first request and kept: an overview, shrunk to
    OVERVIEW_MAX_PX a side when larger, and full-resolution tiles (row 0 = the grid's south)."""

    def __init__(self, grid, overview_max_px=OVERVIEW_MAX_PX):
        self.grid = grid
        self.scale = max(1, -(-max(grid.width, grid.height) // max(1, int(overview_max_px))))
        self.tile_rows = -(-grid.height // TILE_CELLS)
        self.tile_cols = -(-grid.width // TILE_CELLS)
        self._overview = None
        self._tiles = {}
        self._lock = threading.Lock()

    def meta(self, version):
        """The geometry the page places the pictures with (``version`` names this grid)."""
        g = self.grid
        meta = {"width": g.width, "height": g.height, "resolution": g.resolution, "origin": list(g.origin),
                "image": f"/api/map.png?v={version}",
                "overview": {"scale": self.scale, "width": -(-g.width // self.scale),
                             "height": -(-g.height // self.scale)}, "tiles": None}
        if self.scale > 1:
            meta["tiles"] = {"cells": TILE_CELLS, "rows": self.tile_rows, "cols": self.tile_cols,
                             "url": f"/api/map/tile.png?v={version}"}
        return meta

    def overview_png(self):
        with self._lock:
            if self._overview is None:
                self._overview = encode_png(map_image(self.grid, scale=self.scale))
            return self._overview

    def tile_png(self, row, col):
        """PNG of tile (row, col); RequestError outside the grid."""
        if not (0 <= row < self.tile_rows and 0 <= col < self.tile_cols):
            raise RequestError(f"no map tile ({row}, {col}): rows 0..{self.tile_rows - 1}, "
                               f"cols 0..{self.tile_cols - 1}")
        with self._lock:
            if (row, col) not in self._tiles:
                t = TILE_CELLS
                self._tiles[(row, col)] = encode_png(map_image(
                    self.grid, slice(row * t, (row + 1) * t), slice(col * t, (col + 1) * t)))
            return self._tiles[(row, col)]


def tile_index(query):
    """(row, col) of a tile request's query string; RequestError when missing or not integers."""
    values = urllib.parse.parse_qs(query)
    try:
        return tuple(int(values[k][0]) for k in ("row", "col"))
    except (KeyError, ValueError):
        raise RequestError("a map tile needs integer 'row' and 'col' query parameters") from None
