"""What changed on site: regions where the merged map contradicts the BIM.

Two kinds (``bim.CHANGE_KINDS``):

* **new obstacle** — cells the BIM says are free that the scans made occupied:
  p(m_i) >= ``occupied_probability`` and at least ``min_hits`` scans ended in the cell. Cells within
  ``bim_tolerance`` of a BIM-occupied cell are not counted: a laser's returns from a wall spread
  over a cell or two around the modelled surface (range noise, the wall not exactly where it is
  drawn, the grid's 5 cm quantisation), which must not be reported along every wall.
* **missing element** — cells the BIM says are occupied that the scans see through:
  p(m_i) <= ``free_probability`` and at least ``min_misses`` scans crossed the cell, *and* the
  element's whole cross-section there is seen free: the run of BIM-occupied cells through the
  cell along x or along y (at most ``max_wall_thickness`` long, i.e. across the wall, not along
  it) is free from end to end. A wall drawn a cell thicker than it is built (rasterisation puts a
  face lying on a cell border in the next cell) lets beams graze along its face and clear that
  outer strip; that is not a missing wall, and only the cross-section test tells them apart.
  Cells of ``expected_open_classes`` (doors: a closed door leaf in the BIM is seen open on site
  all the time) and transparent cells (never updated) are not counted.

Evidence cells of one kind are grouped into connected regions (8-connectivity, after joining
cells closer than ``merge_distance``; birs_planner.grid.morphology, as scipy.ndimage would). New-obstacle evidence is also joined
across up to ``bridge_unseen`` of BIM-free cells that no beam has crossed: the lidar sees only an
object's faces, and a box passed quickly (or while scans were skipped) may show two end faces
with its interior and a weak side in between; free space seen between two pieces keeps them
apart. Holes are filled (a box seen from all sides is a ring of hit cells around an interior no
beam reaches) and regions smaller than
``min_cells`` or ``min_area_m2`` are dropped. A region's centre and size are those of its bounding
box, in metres in the map frame.
"""
from dataclasses import dataclass
import math
from typing import Tuple

import numpy as np

from birs_planner.grid import morphology

from .log_odds import logit

NEW_OBSTACLE, MISSING_ELEMENT = "new_obstacle", "missing_element"


@dataclass(frozen=True)
class ChangeDetectionParams:
    """Thresholds of change detection (probabilities in (0, 1), distances in metres)."""

    #: A BIM-free cell is a new-obstacle cell from this occupancy probability on.
    occupied_probability: float = 0.65
    #: ... and when at least this many scans ended in it (one scan counts once).
    min_hits: int = 3
    #: A BIM-occupied cell is a missing-element cell at or below this occupancy probability.
    free_probability: float = 0.25
    #: ... and when at least this many scans crossed it.
    min_misses: int = 5
    #: New-obstacle cells closer than this to a BIM-occupied cell are ignored (wall surface noise).
    bim_tolerance: float = 0.1
    #: Evidence cells closer than this belong to the same change.
    merge_distance: float = 0.1
    #: New-obstacle evidence this close across BIM-free cells no beam crossed (an object's
    #: unseen interior) belongs to the same change; 0 turns this off.
    bridge_unseen: float = 1.5
    #: Smallest change, in cells (after filling holes).
    min_cells: int = 4
    #: Smallest change, in square metres (after filling holes).
    min_area_m2: float = 0.02
    #: Missing element: the BIM-occupied run across the wall that must be seen free end to end
    #: is at most this long (m); longer runs are along a wall, not across it.
    max_wall_thickness: float = 0.6
    #: BIM classes whose cells are expected to be seen open on site (never a missing element).
    expected_open_classes: Tuple[str, ...] = ("door",)

    def __post_init__(self):
        for name in ("occupied_probability", "free_probability"):
            v = getattr(self, name)
            if not 0.0 < v < 1.0:
                raise ValueError(f"ChangeDetectionParams.{name} must be in (0, 1), got {v}")
        if not self.free_probability < 0.5 < self.occupied_probability:
            raise ValueError("ChangeDetectionParams: need free_probability < 0.5 < occupied_probability")
        for name in ("min_hits", "min_misses", "min_cells"):
            if int(getattr(self, name)) < 0:
                raise ValueError(f"ChangeDetectionParams.{name} must be >= 0")
        for name in ("bim_tolerance", "merge_distance", "bridge_unseen", "min_area_m2", "max_wall_thickness"):
            v = getattr(self, name)
            if not (v >= 0 and math.isfinite(v)):
                raise ValueError(f"ChangeDetectionParams.{name} must be a finite value >= 0, got {v}")
        object.__setattr__(self, "expected_open_classes", tuple(self.expected_open_classes))


@dataclass
class Region:
    """One detected change, before it gets an id (see change_tracker)."""

    kind: str  #: NEW_OBSTACLE or MISSING_ELEMENT
    center: Tuple[float, float]  #: bounding-box centre, map frame, metres
    size: Tuple[float, float]  #: bounding-box extent (x, y), metres
    cells: int  #: cells in the region (holes filled)
    evidence_cells: int  #: cells that met the thresholds themselves
    bbox: Tuple[int, int, int, int]  #: (row0, row1, col0, col1), end exclusive, grid cells

    @property
    def area_m2(self):
        return self.size[0] * self.size[1]


def _disk(radius_cells):
    r = int(radius_cells)
    yy, xx = np.mgrid[-r:r + 1, -r:r + 1]
    return (xx * xx + yy * yy) <= r * r + 1e-9


def _free_runs(occupied, free, max_len):
    """Cells of runs (along axis 1) of ``occupied`` cells, at most ``max_len`` long, all ``free``."""
    H, W = occupied.shape
    pad = np.zeros((H, 1), dtype=np.int8)
    edges = np.diff(np.concatenate([pad, occupied.astype(np.int8), pad], axis=1), axis=1)
    rows, starts = np.nonzero(edges == 1)  # run starts and ends come in the same (row-major) order
    _, ends = np.nonzero(edges == -1)
    count = np.concatenate([np.zeros((H, 1), dtype=np.int32), np.cumsum(free, axis=1, dtype=np.int32)], axis=1)
    length = ends - starts
    full = (length <= max_len) & (count[rows, ends] - count[rows, starts] == length)
    marks = np.zeros((H, W + 1), dtype=np.int32)
    np.add.at(marks, (rows[full], starts[full]), 1)
    np.add.at(marks, (rows[full], ends[full]), -1)
    return np.cumsum(marks, axis=1)[:, :W] > 0


def seen_through(occupied, free, max_len):
    """Free cells of ``occupied`` whose whole run along x or y (<= max_len cells) is free."""
    return _free_runs(occupied, free, max_len) | _free_runs(occupied.T, free.T, max_len).T


def _bim_free(prior):
    """Cells the BIM prior (trinary occupancy) says are free."""
    return (prior >= 0) & (prior < 50)


def evidence_masks(merged, params=ChangeDetectionParams(), window=None):
    """(new_obstacle, missing_element) bool masks over ``window`` = (row0, row1, col0, col1)."""
    r0, r1, c0, c1 = window if window is not None else (0, merged.shape[0], 0, merged.shape[1])
    sl = (slice(r0, r1), slice(c0, c1))
    L = merged.log_odds[sl]
    prior = merged.prior.occupancy[sl]
    bim_free = _bim_free(prior)
    new = bim_free & (L >= logit(params.occupied_probability)) & (merged.hits[sl] >= params.min_hits)
    tol = int(math.floor(params.bim_tolerance / merged.resolution + 1e-9))
    if tol > 0 and new.any():
        # BIM occupancy around the window too, so walls just outside it count
        R0, R1 = max(r0 - tol, 0), min(r1 + tol, merged.shape[0])
        C0, C1 = max(c0 - tol, 0), min(c1 + tol, merged.shape[1])
        near = morphology.dilate(merged.prior.occupancy[R0:R1, C0:C1] >= 50, _disk(tol))
        new &= ~near[r0 - R0:r0 - R0 + (r1 - r0), c0 - C0:c0 - C0 + (c1 - c0)]
    # missing elements: over the window grown by a wall thickness, so cross-sections crossing
    # the window's border are seen whole
    reach = int(math.ceil(params.max_wall_thickness / merged.resolution)) + 1
    R0, R1 = max(r0 - reach, 0), min(r1 + reach, merged.shape[0])
    C0, C1 = max(c0 - reach, 0), min(c1 + reach, merged.shape[1])
    big = (slice(R0, R1), slice(C0, C1))
    occ_big = merged.prior.occupancy[big] >= 50
    missing = (occ_big & (merged.log_odds[big] <= logit(params.free_probability))
               & (merged.misses[big] >= params.min_misses) & merged.updatable[big])
    names = list(merged.prior.class_names)
    open_ids = [names.index(c) for c in params.expected_open_classes if c in names]
    if open_ids:
        missing &= ~np.isin(merged.prior.classes[big], open_ids)
    if missing.any():
        missing &= seen_through(occ_big, missing, reach - 1)
    missing = missing[r0 - R0:r1 - R0, c0 - C0:c1 - C0]
    return new, missing


def _bridged(mask, labels, n, bridgeable, reach):
    """``labels`` with pieces joined that are at most ``reach`` cells apart through
    ``bridgeable`` cells: each piece grows (4-connected) through those cells and the other
    pieces, within its own bounding window only, and takes the label of every piece it reaches.
    The cost follows the pieces' size, not the map's."""
    parent = np.arange(n + 1)

    def root(i):
        while parent[i] != i:
            i = parent[i]
        return i
    H, W = mask.shape
    passable = bridgeable | mask
    for i, sl in enumerate(morphology.find_objects(labels, n), start=1):
        if sl is None:
            continue
        win = (slice(max(sl[0].start - reach, 0), min(sl[0].stop + reach, H)),
               slice(max(sl[1].start - reach, 0), min(sl[1].stop + reach, W)))
        piece = mask[win] & (labels[win] == i)
        reached = morphology.dilate(piece, iterations=reach, within=passable[win])
        for j in np.unique(labels[win][reached & mask[win]]):
            a, b = root(i), root(int(j))
            if a != b:
                parent[max(a, b)] = min(a, b)
    roots = np.array([root(i) for i in range(n + 1)])
    return roots[labels] if (roots != np.arange(n + 1)).any() else labels


def regions_of(mask, kind, resolution, origin, params=ChangeDetectionParams(), offset=(0, 0), bridgeable=None):
    """Connected regions of an evidence mask -> list of Region (``offset`` = window's (row0, col0)).

    ``bridgeable``: cells (same shape as ``mask``) across which pieces up to
    ``params.bridge_unseen`` apart are one region."""
    if not mask.any():
        return []
    join = int(math.ceil(params.merge_distance / resolution - 1e-9))
    grown = morphology.dilate(mask, _disk(join)) if join > 0 else mask
    labels, n = morphology.label(grown, connectivity=8)
    reach = int(math.ceil(params.bridge_unseen / resolution - 1e-9))
    if n > 1 and bridgeable is not None and reach > 0:
        labels = _bridged(mask, labels, n, bridgeable, reach)
    out = []
    for i, sl in enumerate(morphology.find_objects(labels), start=1):
        if sl is None:
            continue
        own = mask[sl] & (labels[sl] == i)
        rows, cols = np.nonzero(own)
        if rows.size == 0:
            continue
        box = own[rows.min():rows.max() + 1, cols.min():cols.max() + 1]
        filled = int(morphology.fill_holes(box).sum())
        row0 = sl[0].start + int(rows.min()) + offset[0]
        col0 = sl[1].start + int(cols.min()) + offset[1]
        h, w = box.shape
        area = filled * resolution * resolution
        if filled < params.min_cells or area < params.min_area_m2:
            continue
        cx = origin[0] + (col0 + w / 2.0) * resolution
        cy = origin[1] + (row0 + h / 2.0) * resolution
        out.append(Region(kind, (cx, cy), (w * resolution, h * resolution), filled, int(rows.size),
                          (row0, row0 + h, col0, col0 + w)))
    out.sort(key=lambda r: (-r.cells, r.center))
    return out


def detect(merged, params=ChangeDetectionParams()):
    """All changes of a :class:`~bim_map_merge.merged_map.MergedMap` (only where scans reached)."""
    if merged.touched is None:
        return []
    margin = int(math.ceil(params.merge_distance / merged.resolution)) + 1
    r0, r1, c0, c1 = merged.touched
    window = (max(r0 - margin, 0), min(r1 + margin, merged.shape[0]),
              max(c0 - margin, 0), min(c1 + margin, merged.shape[1]))
    new, missing = evidence_masks(merged, params, window)
    offset = (window[0], window[2])
    sl = (slice(window[0], window[1]), slice(window[2], window[3]))
    unseen_free = _bim_free(merged.prior.occupancy[sl]) & (merged.misses[sl] == 0)
    return (regions_of(new, NEW_OBSTACLE, merged.resolution, merged.origin, params, offset, bridgeable=unseen_free)
            + regions_of(missing, MISSING_ELEMENT, merged.resolution, merged.origin, params, offset))


def agrees_with_bim(merged, kind, center, size, params=ChangeDetectionParams(), min_observed=0.5):
    """Has the area of a known change been seen as the BIM has it? (The change is gone.)

    True when at least ``min_observed`` of the area's relevant cells (BIM-free cells for a new
    obstacle, BIM-occupied updatable cells for a missing element) were observed by a scan and none
    of them is evidence of that change any more. An area no scan reached is not evidence either way.
    """
    res = merged.resolution
    c0 = int(math.floor((center[0] - size[0] / 2.0 - merged.origin[0]) / res + 1e-6))
    c1 = int(math.ceil((center[0] + size[0] / 2.0 - merged.origin[0]) / res - 1e-6))
    r0 = int(math.floor((center[1] - size[1] / 2.0 - merged.origin[1]) / res + 1e-6))
    r1 = int(math.ceil((center[1] + size[1] / 2.0 - merged.origin[1]) / res - 1e-6))
    H, W = merged.shape
    c0, c1, r0, r1 = max(c0, 0), min(max(c1, c0 + 1), W), max(r0, 0), min(max(r1, r0 + 1), H)
    if c0 >= c1 or r0 >= r1:
        return False
    window = (r0, r1, c0, c1)
    sl = (slice(r0, r1), slice(c0, c1))
    prior = merged.prior.occupancy[sl]
    if kind == NEW_OBSTACLE:
        relevant = (prior >= 0) & (prior < 50)
    else:
        relevant = (prior >= 50) & merged.updatable[sl]
    n = int(relevant.sum())
    if n == 0:
        return False
    observed = relevant & ((merged.hits[sl] > 0) | (merged.misses[sl] > 0))
    if observed.sum() < min_observed * n:
        return False
    new, missing = evidence_masks(merged, params, window)
    evidence = new if kind == NEW_OBSTACLE else missing
    return not (evidence & relevant).any()
