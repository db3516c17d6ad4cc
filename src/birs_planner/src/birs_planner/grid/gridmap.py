"""A 2-D grid map with an occupancy and a material class per cell, and map_server file I/O.

Array layout is that of ``nav_msgs/OccupancyGrid``: ``occupancy[row, col]`` with row 0 at the
map origin (the *bottom* of the picture), x along columns, y along rows. Occupancy is int8:
0 free, 100 occupied, -1 unknown (values in between are probabilities in percent). Classes are
uint8 indices into ``class_names``; class 0 is "free" (free or unidentified material).

Files follow the ROS map_server conventions exactly:

* ``map.yaml`` with ``image``, ``resolution``, ``origin: [x, y, yaw]``, ``negate``,
  ``occupied_thresh``, ``free_thresh`` and optional ``mode`` (trinary/scale/raw);
* the image is read top row first; a pixel's occupancy probability is ``(255 - v) / 255``
  (or ``v / 255`` with negate); ``p > occupied_thresh`` is occupied, ``p < free_thresh`` free,
  anything else unknown (trinary). In *scale* mode the in-between values are kept as
  percentages; in *raw* mode the pixel value is the occupancy.
* saving writes what ``map_saver`` writes: 0 occupied, 254 free, 205 unknown, trinary,
  thresholds 0.65 / 0.196.
* ``classes.png`` (8-bit, one class id per pixel, same size and orientation as the map image)
  with ``classes.yaml`` (``image``, ``resolution``, ``origin``, ``class_names``).
"""
from dataclasses import dataclass, field
import hashlib
import math
import os
from typing import List, Tuple

import numpy as np
import yaml

from birs_planner.model.elements import MATERIAL_CLASSES
from birs_planner.common.atomic_file import ensure_directory, write_bytes

FREE, OCCUPIED, UNKNOWN = 0, 100, -1


class MapFileError(Exception):
    """A map file that cannot be read; the message names the file and the problem."""


@dataclass(eq=False)
class GridMap:
    occupancy: np.ndarray  #: (H, W) int8
    resolution: float  #: metres per cell
    origin: Tuple[float, float] = (0.0, 0.0)  #: world (x, y) of the corner of cell (0, 0)
    classes: np.ndarray = None  #: (H, W) uint8, class ids; zeros when unknown
    class_names: List[str] = field(default_factory=lambda: list(MATERIAL_CLASSES))
    origin_yaw: float = 0.0  #: kept for round trips; BIRS maps are axis-aligned

    def __post_init__(self):
        self.occupancy = np.ascontiguousarray(self.occupancy, dtype=np.int8)
        if self.occupancy.ndim != 2:
            raise ValueError("occupancy must be a 2-D array")
        if self.classes is None:
            self.classes = np.zeros(self.occupancy.shape, dtype=np.uint8)
        self.classes = np.ascontiguousarray(self.classes, dtype=np.uint8)
        if self.classes.shape != self.occupancy.shape:
            raise ValueError(f"classes {self.classes.shape} and occupancy {self.occupancy.shape} differ in shape")
        if not (self.resolution > 0 and math.isfinite(self.resolution)):
            raise ValueError(f"resolution must be > 0, got {self.resolution}")
        self.origin = (float(self.origin[0]), float(self.origin[1]))

    @property
    def height(self):
        return self.occupancy.shape[0]

    @property
    def width(self):
        return self.occupancy.shape[1]

    def class_id(self, name):
        return self.class_names.index(name)

    def world_to_cell(self, x, y):
        """World metres -> (col, row) integer arrays (may be outside the grid)."""
        col = np.floor((np.asarray(x, dtype=float) - self.origin[0]) / self.resolution).astype(np.int64)
        row = np.floor((np.asarray(y, dtype=float) - self.origin[1]) / self.resolution).astype(np.int64)
        return col, row

    def cell_to_world(self, col, row):
        """Cell (col, row) -> world (x, y) of its centre."""
        x = self.origin[0] + (np.asarray(col, dtype=float) + 0.5) * self.resolution
        y = self.origin[1] + (np.asarray(row, dtype=float) + 0.5) * self.resolution
        return x, y

    def inside(self, col, row):
        col, row = np.asarray(col), np.asarray(row)
        return (col >= 0) & (col < self.width) & (row >= 0) & (row < self.height)

    def occupied_mask(self, threshold=50):
        return self.occupancy >= threshold

    def blocking_mask(self, transparent_classes=(), threshold=50):
        """(H, W) bool: the cells that stop a sensor that sees through ``transparent_classes``
        (a lidar through "glass"): occupied and of none of those classes."""
        block = self.occupied_mask(threshold)
        ids = [self.class_names.index(n) for n in transparent_classes if n in self.class_names]
        if ids:
            block &= ~np.isin(self.classes, np.asarray(ids, dtype=np.uint8))
        return block

    def free_mask(self):
        return (self.occupancy >= 0) & (self.occupancy < 50)

    def digest(self):
        """Content hash (occupancy, classes, geometry): a cache key for derived tables."""
        h = hashlib.sha1()
        h.update(np.asarray([self.width, self.height], dtype=np.int64).tobytes())
        h.update(np.asarray([self.resolution, *self.origin], dtype=np.float64).tobytes())
        h.update(self.occupancy.tobytes())
        h.update(self.classes.tobytes())
        h.update("\0".join(self.class_names).encode())
        return h.hexdigest()

    def position_problem(self, x, y):
        """Why the robot cannot stand at (x, y) on this grid ("" when it can): off the map, in an
        occupied cell, or in unknown space."""
        if not (math.isfinite(x) and math.isfinite(y)):
            return f"({x}, {y}) is not a position"
        col, row = self.world_to_cell(x, y)
        if not self.inside(col, row):
            x0, y0 = self.origin
            return (f"({x:.2f}, {y:.2f}) is off the map ([{x0:.1f}, {x0 + self.width * self.resolution:.1f}] x "
                    f"[{y0:.1f}, {y0 + self.height * self.resolution:.1f}] m)")
        value = int(self.occupancy[row, col])
        if value >= 50:
            return f"({x:.2f}, {y:.2f}) is in an occupied cell ({self.class_names[self.classes[row, col]]})"
        if value < 0:
            return f"({x:.2f}, {y:.2f}) is in unknown space (outside every room)"
        return ""

    def copy(self):
        return GridMap(self.occupancy.copy(), self.resolution, self.origin, self.classes.copy(),
                       list(self.class_names), self.origin_yaw)


# -- map_server files ------------------------------------------------------------------------------
def _read_image(path):
    from PIL import Image
    try:
        with Image.open(path) as im:
            if im.mode not in ("L", "P", "1", "I;16", "I"):
                im = im.convert("L") if "A" not in im.mode else im.convert("LA").getchannel(0)
            return np.asarray(im.convert("L") if im.mode in ("P", "1") else im)
    except FileNotFoundError:
        raise MapFileError(f"{path}: image file not found") from None
    except OSError as exc:
        raise MapFileError(f"{path}: cannot read image ({exc})") from None


def load_map_yaml(path):
    """Read a map_server ``map.yaml`` (+ image, + ``classes.yaml`` beside it when present)."""
    path = os.path.abspath(path)
    try:
        with open(path) as f:
            meta = yaml.safe_load(f)
    except FileNotFoundError:
        raise MapFileError(f"{path}: no such file") from None
    except yaml.YAMLError as exc:
        raise MapFileError(f"{path}: not valid YAML ({exc})") from None
    if not isinstance(meta, dict):
        raise MapFileError(f"{path}: expected a mapping with image, resolution, origin, ...")
    for key in ("image", "resolution", "origin"):
        if key not in meta:
            raise MapFileError(f"{path}: missing required key '{key}'")
    try:
        resolution = float(meta["resolution"])
        origin = [float(v) for v in meta["origin"]]
        negate = int(meta.get("negate", 0))
        occ_t = float(meta.get("occupied_thresh", 0.65))
        free_t = float(meta.get("free_thresh", 0.196))
    except (TypeError, ValueError) as exc:
        raise MapFileError(f"{path}: bad value ({exc})") from None
    if len(origin) != 3:
        raise MapFileError(f"{path}: origin must be [x, y, yaw], got {meta['origin']!r}")
    if resolution <= 0:
        raise MapFileError(f"{path}: resolution must be > 0, got {resolution}")
    mode = str(meta.get("mode", "trinary")).lower()
    if mode not in ("trinary", "scale", "raw"):
        raise MapFileError(f"{path}: mode must be trinary, scale or raw, got {mode!r}")
    image = os.path.join(os.path.dirname(path), str(meta["image"]))
    pixels = _read_image(image).astype(np.float64)
    if pixels.ndim == 3:
        pixels = pixels.mean(axis=2)
    if mode == "raw":
        occ = np.clip(pixels, -1, 100)
        occ[pixels > 100] = UNKNOWN
        occupancy = occ.astype(np.int8)
    else:
        p = pixels / 255.0 if negate else (255.0 - pixels) / 255.0
        occupancy = np.full(p.shape, UNKNOWN, dtype=np.int8)
        occupancy[p > occ_t] = OCCUPIED
        occupancy[p < free_t] = FREE
        if mode == "scale":
            between = (p >= free_t) & (p <= occ_t)
            occupancy[between] = np.round(99 * (p[between] - free_t) / (occ_t - free_t)).astype(np.int8)
    occupancy = occupancy[::-1].copy()  # image top row is the map's last row
    grid = GridMap(occupancy, resolution, (origin[0], origin[1]), origin_yaw=origin[2])
    classes_yaml = os.path.join(os.path.dirname(path), "classes.yaml")
    if os.path.exists(classes_yaml):
        load_classes_yaml(classes_yaml, grid)
    return grid


def load_classes_yaml(path, grid):
    """Attach ``classes.png`` described by ``classes.yaml`` to ``grid`` (same shape required)."""
    try:
        with open(path) as f:
            meta = yaml.safe_load(f) or {}
    except (OSError, yaml.YAMLError) as exc:
        raise MapFileError(f"{path}: cannot read ({exc})") from None
    names = meta.get("class_names")
    if not isinstance(names, list) or not names:
        raise MapFileError(f"{path}: missing class_names list")
    classes = _read_image(os.path.join(os.path.dirname(path), str(meta.get("image", "classes.png"))))
    classes = classes[::-1]
    if classes.shape != grid.occupancy.shape:
        raise MapFileError(f"{path}: classes image is {classes.shape[1]}x{classes.shape[0]}, "
                           f"map is {grid.width}x{grid.height}")
    if classes.max(initial=0) >= len(names):
        raise MapFileError(f"{path}: class id {int(classes.max())} has no name ({len(names)} names)")
    grid.classes = np.ascontiguousarray(classes, dtype=np.uint8)
    grid.class_names = [str(n) for n in names]
    return grid


def save_map(grid, directory, basename="map", with_classes=True):
    """Write ``basename.pgm`` + ``basename.yaml`` (map_saver format) and classes.png/.yaml."""
    import io
    from PIL import Image
    ensure_directory(directory)
    occ = grid.occupancy[::-1]
    pixels = np.full(occ.shape, 205, dtype=np.uint8)
    pixels[(occ >= 0) & (occ <= 25)] = 254  # map_saver: free below 25 %, occupied from 65 %
    pixels[occ >= 65] = 0
    pgm = b"P5\n# CREATOR: birs_planner gridmap %.3f m/pix\n%d %d\n255\n" % (
        grid.resolution, grid.width, grid.height) + pixels.tobytes()
    write_bytes(os.path.join(directory, basename + ".pgm"), pgm)
    meta = {"image": basename + ".pgm", "resolution": float(grid.resolution),
            "origin": [float(grid.origin[0]), float(grid.origin[1]), float(grid.origin_yaw)],
            "negate": 0, "occupied_thresh": 0.65, "free_thresh": 0.196}
    write_bytes(os.path.join(directory, basename + ".yaml"),
                yaml.safe_dump(meta, default_flow_style=None, sort_keys=False).encode())
    if with_classes:
        buf = io.BytesIO()
        Image.fromarray(np.ascontiguousarray(grid.classes[::-1]), mode="L").save(buf, format="PNG")
        write_bytes(os.path.join(directory, "classes.png"), buf.getvalue())
        cmeta = {"image": "classes.png", "resolution": float(grid.resolution),
                 "origin": meta["origin"], "class_names": list(grid.class_names)}
        write_bytes(os.path.join(directory, "classes.yaml"),
                    yaml.safe_dump(cmeta, default_flow_style=None, sort_keys=False).encode())
    return os.path.join(directory, basename + ".yaml")
