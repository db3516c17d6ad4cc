"""Rasterise the building model into an occupancy grid and a material-class grid.

The real element geometry (the IFC meshes, openings already cut by ifcopenshell) is sliced
by the horizontal plane at the lidar height above the storey floor. Each element's
cross-section is filled (even-odd scanlines on the cell centres) and its outline drawn (so a
wall thinner than a cell still shows), with the element's material class. So, at 0.3 m:

* door openings are free (the wall is cut there; door leaves are open unless listed in
  ``closed_doors``), and the cells of the opening are marked free even where no IfcSpace
  covers them; so are the strips of the door-less passages (:mod:`birs_planner.bim.passages`);
* a window's sill is wall, its glass (above the sill) is not in the slice;
* a curtain wall is class "glass".

Cells inside a room footprint that no element occupies are free; everything else is unknown.
"""
from dataclasses import dataclass, field
import hashlib
import math
import os
from typing import Sequence

import numpy as np

from birs_planner.common.atomic_file import replacing
from birs_planner.model.elements import MATERIAL_CLASSES, on_storey
from birs_planner.common.cache_files import prune_least_recent
from birs_planner.model.transitions import find_transitions
from birs_planner.grid.gridmap import FREE, OCCUPIED, UNKNOWN, GridMap

CLASS_ID = {name: i for i, name in enumerate(MATERIAL_CLASSES)}
#: Drawing order: later classes win where two elements share a cell (glass first, so a
#: concrete wall that touches the curtain wall keeps its own cells).
DRAW_ORDER = ("glass", "other", "drywall", "concrete", "furniture", "door")
#: m beyond a lift's car kept free where unknown: its doorway through the shaft's wall line.
LIFT_DOORWAY_M = 0.3
#: Half-depth (m) of the free strip kept through every door opening, across the wall.
DOOR_STRIP_HALF_DEPTH = 0.35


@dataclass(frozen=True)
class RasterOptions:
    resolution: float = 0.05  #: metres per cell
    lidar_height: float = 0.3  #: slice height above the storey elevation, metres
    storey: str = ""  #: storey name; "" = the storey with the most rooms
    margin: float = 1.0  #: free border around the building, metres
    closed_doors: Sequence[str] = field(default_factory=tuple)  #: door names/ids drawn closed ("*" = all)

    def __post_init__(self):
        if not (self.resolution > 0 and math.isfinite(self.resolution)):
            raise ValueError(f"resolution must be a positive number of metres, got {self.resolution}")
        if self.resolution < 0.005:
            raise ValueError(f"resolution {self.resolution} m is finer than 5 mm: the grid would be huge")
        if not math.isfinite(self.lidar_height) or self.lidar_height <= 0:
            raise ValueError(f"lidar_height must be > 0 m, got {self.lidar_height}")


def slice_mesh(mesh, z):
    """Segments (S, 2, 2) where the plane at height z cuts the mesh triangles."""
    tri = mesh.triangles()
    d = tri[:, :, 2] - z
    crossing = (d.min(axis=1) < 0) & (d.max(axis=1) > 0)
    tri, d = tri[crossing], d[crossing]
    if not len(tri):
        return np.zeros((0, 2, 2))
    points = []
    for a, b in ((0, 1), (1, 2), (2, 0)):
        da, db = d[:, a], d[:, b]
        cut = (da < 0) != (db < 0)
        t = np.where(cut, da / np.where(cut, da - db, 1.0), 0.0)
        p = tri[:, a, :2] + t[:, None] * (tri[:, b, :2] - tri[:, a, :2])
        points.append((cut, p))
    # every crossing triangle has exactly two cut edges
    cuts = np.stack([c for c, _ in points], axis=1)
    pts = np.stack([p for _, p in points], axis=1)
    order = np.argsort(~cuts, axis=1, kind="stable")[:, :2]
    seg = np.take_along_axis(pts, order[:, :, None], axis=1)
    return seg


def _fill_segments(mask, segments, grid):
    """Even-odd fill of closed outlines given as segments, on cell centres; draws outlines too.
    Sets cells of ``mask`` (never clears any) and returns the window (row0, row1, col0, col1),
    ends exclusive, that holds every cell it set, or None: the work follows the outline's size,
    not the map's (469 rooms on a 12 M cell floor)."""
    if not len(segments):
        return None
    window = [grid.height, 0, grid.width, 0]

    def cover(rows, cols):
        if rows.size:
            window[0], window[1] = min(window[0], int(rows.min())), max(window[1], int(rows.max()) + 1)
            window[2], window[3] = min(window[2], int(cols.min())), max(window[3], int(cols.max()) + 1)
    res, (ox, oy) = grid.resolution, grid.origin
    y0, y1 = segments[:, 0, 1], segments[:, 1, 1]
    r_lo = max(0, int(math.floor((min(y0.min(), y1.min()) - oy) / res)))
    r_hi = min(grid.height - 1, int(math.ceil((max(y0.max(), y1.max()) - oy) / res)))
    if r_lo <= r_hi:
        rows = np.arange(r_lo, r_hi + 1)
        yc = oy + (rows + 0.5) * res
        lo, hi = np.minimum(y0, y1), np.maximum(y0, y1)
        spans = (lo[None, :] <= yc[:, None]) & (yc[:, None] < hi[None, :])
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (yc[:, None] - y0[None, :]) / (y1 - y0)[None, :]
        x = segments[:, 0, 0][None, :] + t * (segments[:, 1, 0] - segments[:, 0, 0])[None, :]
        x = np.where(spans, x, np.inf)
        x.sort(axis=1)
        n = spans.sum(axis=1)
        pairs = x.shape[1] // 2
        if pairs:
            xa, xb = x[:, 0:2 * pairs:2], x[:, 1:2 * pairs:2]
            valid = np.isfinite(xb) & (np.arange(pairs)[None, :] < (n // 2)[:, None])
            xa, xb = np.where(valid, xa, ox), np.where(valid, xb, ox)
            ca = np.ceil((xa - ox) / res - 0.5).astype(np.int64)
            cb = np.floor((xb - ox) / res - 0.5).astype(np.int64)
            ca = np.clip(ca, 0, grid.width)
            cb = np.clip(cb, -1, grid.width - 1)
            valid &= ca <= cb
            if valid.any():
                rr = np.broadcast_to(rows[:, None], ca.shape)[valid]
                ca, cb = ca[valid], cb[valid]
                c_lo, c_hi = int(ca.min()), int(cb.max())
                diff = np.zeros((len(rows), c_hi - c_lo + 2), dtype=np.int32)
                np.add.at(diff, (rr - r_lo, ca - c_lo), 1)
                np.add.at(diff, (rr - r_lo, cb + 1 - c_lo), -1)
                mask[r_lo:r_hi + 1, c_lo:c_hi + 1] |= np.cumsum(diff, axis=1)[:, :c_hi - c_lo + 1] > 0
                cover(np.array([r_lo, r_hi]), np.array([c_lo, c_hi]))
    # outlines: sample each segment at a quarter cell
    length = np.hypot(*(segments[:, 1] - segments[:, 0]).T)
    steps = np.maximum(1, np.ceil(length / (0.25 * res)).astype(np.int64))
    seg_idx = np.repeat(np.arange(len(segments)), steps + 1)
    t = np.concatenate([np.linspace(0.0, 1.0, s + 1) for s in steps])
    p = segments[seg_idx, 0] + t[:, None] * (segments[seg_idx, 1] - segments[seg_idx, 0])
    col, row = grid.world_to_cell(p[:, 0], p[:, 1])
    ok = grid.inside(col, row)
    mask[row[ok], col[ok]] = True
    cover(row[ok], col[ok])
    return tuple(window) if window[0] < window[1] else None


def _fill_polygon(mask, polygon, grid):
    """Set the cells of ``mask`` whose centre lies inside a polygon [(x, y), ...]."""
    pts = np.asarray(polygon, dtype=float)
    return _fill_segments(mask, np.stack([pts, np.roll(pts, -1, axis=0)], axis=1), grid)


def polygon_cells(polygon, grid):
    """(row0, col0, mask): the cells of ``grid`` whose centre lies inside a polygon [(x, y), ...],
    as a boolean mask of the window of the polygon's bounding box starting at (row0, col0); None
    when the polygon lies outside the grid. The work follows the polygon's size, not the map's."""
    pts = np.asarray(polygon, dtype=float)
    if len(pts) < 3:
        return None
    res, (ox, oy) = grid.resolution, grid.origin
    c0, r0 = (max(0, int(math.floor((v - o) / res)) - 1) for v, o in ((pts[:, 0].min(), ox), (pts[:, 1].min(), oy)))
    c1 = min(grid.width, int(math.ceil((pts[:, 0].max() - ox) / res)) + 1)
    r1 = min(grid.height, int(math.ceil((pts[:, 1].max() - oy) / res)) + 1)
    if r0 >= r1 or c0 >= c1:
        return None
    window = GridMap(np.zeros((r1 - r0, c1 - c0), dtype=np.int8), res, (ox + c0 * res, oy + r0 * res))
    mask = np.zeros(window.occupancy.shape, dtype=bool)
    _fill_polygon(mask, pts, window)
    return r0, c0, mask


def room_floor(grid, room):
    """(row0, col0, mask) of a room's floor: the cells inside its footprint that the grid has
    free (walls, furniture and unknown cells are not floor the robot can scan), as a mask of the
    footprint's bounding box; None when the room lies outside the grid. What laser coverage is
    measured on (bim_map_merge.coverage) and planned for (planning.viewpoints)."""
    cells = polygon_cells(room.footprint, grid)
    if cells is None:
        return None
    r0, c0, inside = cells
    h, w = inside.shape
    return r0, c0, inside & (grid.occupancy[r0:r0 + h, c0:c0 + w] == FREE)


def _polygon_mask(polygon, grid):
    """Cells whose centre lies inside a polygon [(x, y), ...]."""
    mask = np.zeros(grid.occupancy.shape, dtype=bool)
    _fill_polygon(mask, polygon, grid)
    return mask


def _strip(center, across, width, depth, grid, mask=None):
    """Cells of a width x depth rectangle centred on ``center``, ``across`` (unit) along its depth
    (set in ``mask`` when given, else in a new one)."""
    sx, sy = across
    ax, ay = -sy, sx  # along the wall
    cx, cy = center[0], center[1]
    w, d = 0.5 * width, 0.5 * depth
    corners = [(cx + ax * u + sx * v, cy + ay * u + sy * v) for u, v in ((-w, -d), (w, -d), (w, d), (-w, d))]
    if mask is None:
        return _polygon_mask(corners, grid)
    _fill_polygon(mask, corners, grid)
    return mask


def _door_strip(door, grid, mask=None):
    """Cells of the opening of a door: width x 2*DOOR_STRIP_HALF_DEPTH, across the wall."""
    return _strip(door.center, door.swing_direction, door.opening_width, 2 * DOOR_STRIP_HALF_DEPTH, grid, mask)


def _passage_strip(passage, grid, mask=None):
    """Cells of a door-less passage: its free width, across the boundary (at least a door's depth)."""
    return _strip(passage.center, passage.normal, passage.width, max(passage.depth, 2 * DOOR_STRIP_HALF_DEPTH), grid,
                  mask)


def rasterize(building, resolution=0.05, lidar_height=0.3, storey="", margin=1.0, closed_doors=(), cache_dir=None,
              transitions=None):
    """Building -> GridMap (occupancy + material classes) sliced at ``lidar_height``.

    ``cache_dir``: keep the expensive part (rooms, doors, element slices) on disk, keyed by the
    geometry and the options; the strips of the door-less passages and the lifts' cars are cheap
    and always drawn afresh, so the import (which finds the passages on the grid) and the map
    server share it. ``transitions``: the lifts whose cars are floor on every storey they serve
    (default: the model's, model.transitions; a site file's come from the caller)."""
    opts = RasterOptions(resolution, lidar_height, storey, margin, tuple(closed_doors))
    level = building.storey(opts.storey)
    level_name = level.name if level is not None else ""
    grid = _cached_base(building, opts, level, cache_dir) if cache_dir else _base_grid(building, opts, level)
    strips = np.zeros(grid.occupancy.shape, dtype=bool)
    for p in building.passages:
        if on_storey(p.storey, level_name) and p.joins():
            _passage_strip(p, grid, strips)
    # a shaft that is no room of this storey: the car, and its doorway through the shaft's wall
    # line, are floor the robot rides from (only unknown cells: the shaft's walls stay)
    for t in find_transitions(building) if transitions is None else transitions:
        if t.kind == "lift" and t.passable and level_name in t.storeys:
            (x, y), (hx, hy) = t.position, (t.half_size[0] + LIFT_DOORWAY_M, t.half_size[1] + LIFT_DOORWAY_M)
            _fill_polygon(strips, [(x - hx, y - hy), (x + hx, y - hy), (x + hx, y + hy), (x - hx, y + hy)], grid)
    # what drawing them with the rooms would give: elements stay occupied, only unknown turns free
    grid.occupancy[strips & (grid.occupancy == UNKNOWN)] = FREE
    return grid


def _base_grid(building, opts, level):
    """The grid of ``level`` without the passage strips: rooms, open doors, element slices."""
    level_name = level.name if level is not None else ""
    z = (level.elevation if level is not None else 0.0) + opts.lidar_height + 1e-7
    rooms = [r for r in building.rooms if on_storey(r.storey, level_name)]
    closed = set(opts.closed_doors)
    all_closed = "*" in closed or "all" in closed
    closed_door_ids = {d.id for d in building.doors if all_closed or d.name in closed or d.id in closed}
    unknown = closed - {"*", "all"} - {d.name for d in building.doors} - {d.id for d in building.doors}
    if unknown:
        raise ValueError(f"closed_doors: unknown door(s) {', '.join(sorted(unknown))}")
    elements = []
    for e in building.elements_on(level_name):
        if e.mesh is None:
            continue
        if e.category == "door" and e.id not in closed_door_ids:
            continue  # open door leaves do not block the opening
        if e.category == "lift":
            continue  # a lift's car moves: where it stands is not a wall
        if e.mesh.crosses_height(z):
            elements.append(e)

    xs, ys = [], []
    for r in rooms:
        xs += [p[0] for p in r.footprint]
        ys += [p[1] for p in r.footprint]
    for e in elements:
        x0, y0, x1, y1 = e.mesh.bounds_xy()
        xs += [x0, x1]
        ys += [y0, y1]
    if not xs:
        raise ValueError(f"storey {level_name!r} has no rooms or elements to rasterise")
    res = opts.resolution
    ox = math.floor((min(xs) - opts.margin) / res) * res
    oy = math.floor((min(ys) - opts.margin) / res) * res
    width = int(math.ceil((max(xs) + opts.margin - ox) / res))
    height = int(math.ceil((max(ys) + opts.margin - oy) / res))
    if width * height > 60_000_000:
        raise ValueError(f"grid of {width} x {height} cells at {res} m is too large; use a coarser resolution")

    grid = GridMap(np.full((height, width), UNKNOWN, dtype=np.int8), res, (ox, oy))
    room_area = np.zeros(grid.occupancy.shape, dtype=bool)
    for r in rooms:
        _fill_polygon(room_area, r.footprint, grid)
    for d in building.doors:
        if on_storey(d.storey, level_name) and d.id not in closed_door_ids and d.joins():
            _door_strip(d, grid, room_area)
    grid.occupancy[room_area] = FREE

    occupied = np.zeros(grid.occupancy.shape, dtype=bool)
    scratch = np.zeros(grid.occupancy.shape, dtype=bool)  # one element's cells, cleared after use
    for cls in DRAW_ORDER:
        for e in elements:
            if e.material_class != cls:
                continue
            window = _fill_segments(scratch, slice_mesh(e.mesh, z), grid)
            if window is None:
                continue
            win = np.s_[window[0]:window[1], window[2]:window[3]]
            mask = scratch[win]
            grid.classes[win][mask] = CLASS_ID[cls]
            occupied[win] |= mask
            mask[...] = False
    grid.occupancy[occupied] = OCCUPIED
    grid.classes[~occupied] = CLASS_ID["free"]
    return grid


# -- the on-disk cache of base grids ----------------------------------------------------------------
#: Bump when _base_grid() draws differently: old cache entries are then never matched.
RASTER_VERSION = 1
#: Base grids kept on disk (the most recently used; one is a few MB).
GRID_CACHE_ENTRIES = 32


def geometry_digest(building):
    """Hash of everything _base_grid() reads: storeys, room footprints, doors, element meshes.
    Passages (drawn afterwards) and site knowledge (scan dates, hazards, equipment) are not in it."""
    h = hashlib.sha1(f"raster v{RASTER_VERSION}".encode())

    def text(*values):
        h.update(repr(values).encode())
    for st in building.storeys:
        text(st.id, st.name, st.elevation)
    for r in building.rooms:
        text(r.id, r.storey, r.footprint)
    for d in building.doors:
        text(d.id, d.name, d.storey, d.center, d.swing_direction, d.width, d.back_room, d.swing_room)
    for e in building.elements:
        text(e.id, e.name, e.storey, e.category, e.material_class)
        if e.mesh is not None:
            h.update(e.mesh.vertices.tobytes())
            h.update(e.mesh.faces.tobytes())
    return h.hexdigest()


def _cached_base(building, opts, level, cache_dir):
    """_base_grid() from ``cache_dir`` when this geometry was rasterised with these options before
    (an .npz per entry, written atomically; an unreadable entry is rebuilt)."""
    level_key = (level.name, level.elevation) if level is not None else ("", 0.0)
    options = (opts.resolution, opts.lidar_height, level_key, opts.margin, tuple(sorted(opts.closed_doors)))
    key = hashlib.sha1(f"{geometry_digest(building)}|{options!r}".encode()).hexdigest()[:24]
    path = os.path.join(cache_dir, f"grid-{key}.npz")
    try:
        with np.load(path, allow_pickle=False) as z:
            meta = z["meta"]
            grid = GridMap(z["occupancy"], float(meta[0]), (float(meta[1]), float(meta[2])), z["classes"],
                           [str(n) for n in z["class_names"]])
        os.utime(path)  # recently used: kept by prune_least_recent
        return grid
    except (OSError, KeyError, ValueError):
        pass
    grid = _base_grid(building, opts, level)
    try:
        os.makedirs(cache_dir, mode=0o700, exist_ok=True)
        with replacing(path) as f:
            np.savez(f, occupancy=grid.occupancy, classes=grid.classes, class_names=np.array(grid.class_names),
                     meta=np.array([grid.resolution, *grid.origin]))
        prune_least_recent(cache_dir, "grid-", ".npz", GRID_CACHE_ENTRIES)
    except OSError:
        pass  # a read-only cache only costs the rasterisation next time
    return grid


# -- pictures for people -------------------------------------------------------------------------
CLASS_COLOURS = {
    "free": (255, 255, 255), "concrete": (90, 90, 90), "drywall": (170, 140, 110), "glass": (40, 170, 255),
    "door": (150, 80, 30), "furniture": (60, 160, 60), "other": (200, 60, 160),
}
UNKNOWN_COLOUR = (215, 215, 215)


def class_image(grid):
    """(H, W, 3) uint8 RGB picture of the classes, top row = north, unknown in light grey."""
    img = np.empty(grid.occupancy.shape + (3,), dtype=np.uint8)
    img[:] = UNKNOWN_COLOUR
    img[grid.occupancy == FREE] = CLASS_COLOURS["free"]
    for i, name in enumerate(grid.class_names):
        if name == "free":
            continue
        img[(grid.classes == i) & (grid.occupancy >= 50)] = CLASS_COLOURS.get(name, (0, 0, 0))
    return img[::-1]


def preview_labels(grid, building, storey):
    """(x, y, text, high hazard) of the room labels a preview of ``storey``'s grid shows: the rooms
    of that storey only (another storey's rooms lie over the same plan)."""
    x0, y0 = grid.origin
    x1, y1 = x0 + grid.width * grid.resolution, y0 + grid.height * grid.resolution
    labels = []
    for r in building.rooms_on(storey):
        if x0 <= r.center[0] <= x1 and y0 <= r.center[1] <= y1:
            hazard = {"high": " ⚠ high hazard", "low": " (low hazard)"}.get(r.hazard_level, "")
            labels.append((r.center[0], r.center[1], f"{r.name}\n{r.long_name}{hazard}", r.hazard_level == "high"))
    return labels


def save_preview(grid, building, path, title="", storey=None):
    """A coloured PNG with the labels of the rooms of ``storey`` (default: the building's active
    storey, the one the grid was rasterised for by default) (matplotlib, headless)."""
    storey = building.storey_name() if storey is None else storey
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch
    x0, y0 = grid.origin
    extent = (x0, x0 + grid.width * grid.resolution, y0, y0 + grid.height * grid.resolution)
    aspect = grid.height / max(grid.width, 1)
    fig, ax = plt.subplots(figsize=(14, max(4.0, 14 * aspect + 1.2)), dpi=110)
    ax.imshow(class_image(grid), extent=extent, interpolation="nearest")
    for x, y, text, high in preview_labels(grid, building, storey):
        ax.text(x, y, text, ha="center", va="center", fontsize=7, color="darkred" if high else "black")
    used = sorted({int(c) for c in np.unique(grid.classes[grid.occupancy >= 50])})
    ax.legend(handles=[Patch(color=np.array(CLASS_COLOURS.get(grid.class_names[i], (0, 0, 0))) / 255,
                             label=grid.class_names[i]) for i in used],
              loc="upper right", fontsize=8, framealpha=0.9)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title or f"{building.name}, {storey or 'no storey'}: BIM grid at {grid.resolution} m")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
