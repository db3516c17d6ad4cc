"""Inverse sensor model of a 2-D laser: which cells one scan says are occupied and which free.

For every beam (Probabilistic Robotics, table 9.2, with OctoMap's ray insertion, section 5.1):

* a *return* (range_min <= range < the usable range) marks the cell the beam ends in as a
  **hit** and every cell it crosses before that as a **miss**;
* a *long return* (usable range <= range < the scan's range_max, when ``max_range`` caps the
  usable range below the sensor's) marks every cell up to ``max_clear_range`` as a miss and
  nothing as a hit: something is out there, but too far to place reliably (GMapping's
  ``maxUrange``);
* a *no-return* (range >= range_max, +inf, and NaN by default) does the same when
  ``no_return_clears`` (the beam saw free space but no obstacle), and is ignored otherwise;
* an *invalid* reading (below range_min, -inf, or NaN when ``nan_is_no_return`` is False) is
  ignored. REP 117 reserves NaN for "no measurement"; many drivers and simulators emit it for
  "nothing in range", hence the switch.

Per scan every cell is updated at most once, and a hit wins over a miss (OctoMap's
``insertPointCloud``): a cell one beam ends in and another beam crosses counts as a hit, and a cell
crossed by 50 beams near the sensor gets one miss, not 50.

Transparent cells. A laser does not see glass: a beam goes through a glazed wall and returns
from whatever lies behind it. So a cell whose BIM class is in ``transparent_classes`` (glass by
default) is never updated by a scan: a beam crossing it is no evidence that it is free (it would
cross it whether the glass is there or not), and a beam that *ends* in it did not return from
the glass either (it returned from a mullion, dirt or something just behind it), so it is no
evidence for the glass. Such cells keep their BIM prior for good; everything else along the beam
is updated normally.
"""
from dataclasses import dataclass, field
import math
from typing import Optional, Tuple

import numpy as np

from . import raycasting

RETURN, LONG_RETURN, NO_RETURN, INVALID = 0, 1, 2, 3


@dataclass(frozen=True)
class SensorModelParams:
    """How laser readings become hit and miss cells."""

    #: Readings below this (metres) are invalid and ignored (sensor blind zone, robot body).
    range_min: float = 0.0
    #: Returns at or beyond this (metres) only clear (long returns); None = the scan's range_max.
    #: Long returns have the largest footprint between beams, so mapping from old logs caps them.
    max_range: Optional[float] = None
    #: How far a beam without a usable return clears (metres); None = the usable range.
    max_clear_range: Optional[float] = None
    #: Readings at or beyond the scan's range_max (and +inf) clear up to max_clear_range; False:
    #: they are ignored, as GMapping does. Old SICK logs need False: their "no return" code
    #: (81.83 / 81.91 m) also stands for dazzle and measurement errors, against walls too.
    no_return_clears: bool = True
    #: True: NaN means "nothing in range" (a no-return); False: NaN is ignored (REP 117).
    nan_is_no_return: bool = True
    #: Class names the laser sees through (never updated by any beam); see the module docstring.
    transparent_classes: Tuple[str, ...] = field(default=("glass",))
    #: A return clears only up to this many metres short of its end (the hit cell is still hit):
    #: where the surface is, is uncertain by the pose error, and a beam that ends a little
    #: *behind* a thin wall (the estimate a few cm off) must not clear the wall's cells.
    hit_margin: float = 0.0

    def __post_init__(self):
        if not (self.range_min >= 0 and math.isfinite(self.range_min)):
            raise ValueError(f"SensorModelParams.range_min must be a finite value >= 0, got {self.range_min}")
        if not (self.hit_margin >= 0 and math.isfinite(self.hit_margin)):
            raise ValueError(f"SensorModelParams.hit_margin must be a finite value >= 0, got {self.hit_margin}")
        for name in ("max_range", "max_clear_range"):
            v = getattr(self, name)
            if v is not None and not (v > 0 and math.isfinite(v)):
                raise ValueError(f"SensorModelParams.{name} must be a finite value > 0 or None, got {v}")
        object.__setattr__(self, "transparent_classes", tuple(self.transparent_classes))

    def usable_range(self, range_max):
        """The range from which a reading is no longer a return: min(range_max, max_range)."""
        r = float(range_max) if range_max is not None and math.isfinite(range_max) and range_max > 0 else math.inf
        if self.max_range is not None:
            r = min(r, self.max_range)
        if not math.isfinite(r):
            raise ValueError("a scan needs a finite range_max > 0 (or set SensorModelParams.max_range)")
        return r

    def clear_range(self, range_max):
        """How far a beam without a usable return clears: max_clear_range, never beyond the usable range."""
        usable = self.usable_range(range_max)
        return usable if self.max_clear_range is None else min(self.max_clear_range, usable)


def classify(ranges, range_max, params=SensorModelParams()):
    """Kind of each reading (RETURN / LONG_RETURN / NO_RETURN / INVALID) and the metres its beam
    updates (the range for a return, the clear range for the others, 0 when ignored)."""
    r = np.asarray(ranges, dtype=np.float64)
    usable = params.usable_range(range_max)
    clear = params.clear_range(range_max)
    sensor_max = float(range_max) if range_max is not None and math.isfinite(range_max) and range_max > 0 else math.inf
    kind = np.full(r.shape, INVALID, dtype=np.int8)
    nan = np.isnan(r)
    with np.errstate(invalid="ignore"):
        ok = ~nan & (r >= params.range_min)
        kind[ok & (r < usable)] = RETURN
        kind[ok & (r >= usable) & (r < sensor_max)] = LONG_RETURN
        kind[ok & (r >= sensor_max)] = NO_RETURN
    if params.nan_is_no_return:
        kind[nan] = NO_RETURN
    if not params.no_return_clears:
        kind[kind == NO_RETURN] = INVALID
    length = np.where(kind == RETURN, np.where(nan, 0.0, r), np.where(kind == INVALID, 0.0, clear))
    return kind, length


def _beam_geometry(grid_origin, resolution, pose, angles, ranges, range_max, params):
    x, y, yaw = (float(v) for v in pose)
    if not all(math.isfinite(v) for v in (x, y, yaw)):
        raise ValueError(f"laser pose must be finite, got {pose!r}")
    angles = np.asarray(angles, dtype=np.float64).ravel()
    ranges = np.asarray(ranges, dtype=np.float64).ravel()
    if angles.shape != ranges.shape:
        raise ValueError(f"{ranges.size} ranges for {angles.size} beam angles")
    kind, length = classify(ranges, range_max, params)
    use = kind != INVALID
    sx = (x - grid_origin[0]) / resolution
    sy = (y - grid_origin[1]) / resolution
    a = yaw + angles[use]
    reach = length[use] / resolution
    is_return = kind[use] == RETURN
    clear = np.maximum(reach - np.where(is_return, params.hit_margin / resolution, 0.0), 0.0)
    ca, sa = np.cos(a), np.sin(a)
    return sx, sy, sx + reach * ca, sy + reach * sa, sx + clear * ca, sy + clear * sa, is_return


def _unique(flat, scratch):
    """Unique values of ``flat`` (unordered) in O(n) using ``scratch`` (int array >= max(flat)+1).

    Write each element's position into scratch at its value; the element whose position
    survives is the last occurrence of that value, so exactly one per distinct value is kept.
    Only the entries at ``flat`` are read, so ``scratch`` need not be initialised.
    """
    pos = np.arange(flat.size, dtype=scratch.dtype)
    scratch[flat] = pos
    return flat[scratch[flat] == pos]


#: The largest stamp an int32 mark can hold.
_MARK_MAX = np.iinfo(np.int32).max


class Scratch:
    """Reusable work arrays of one grid's size (avoid a 16 MB allocation per scan).

    ``array`` (int32, uninitialised) is the vectorised :func:`scan_cells`' (it never reads an
    entry it has not written in the same call). The native kernel (:mod:`.scan_native`) gets
    its own arrays on first use, so the two never see each other's values: ``marks`` (int32,
    zeroed once when made), where a call leaves its ``stamp`` in each cell it reported, and
    ``cells`` (int64), its output buffer. Untouched pages of either array cost no memory, so a
    map served by one method pays for that one only.
    """

    def __init__(self, n_cells):
        self.n_cells = int(n_cells)
        self.array = np.empty(self.n_cells, dtype=np.int32)
        self.marks = None
        self.cells = None
        self.stamp = 0  #: the stamp of the last native call (0: none yet)

    def next_stamp(self):
        """The marks and a stamp for the next native call: a value no mark holds.

        Stamps go up by one a call, from 1; past INT32_MAX (two billion scans) the marks are
        zeroed and the stamps start again."""
        if self.marks is None:
            self.marks = np.zeros(self.n_cells, dtype=np.int32)
            self.stamp = 0
        stamp = self.stamp + 1
        if stamp > _MARK_MAX:
            self.marks.fill(0)
            stamp = 1
        self.stamp = stamp
        return self.marks, stamp

    def cell_buffer(self):
        """The native kernel's output: room for every cell of the grid (hits and misses are disjoint)."""
        if self.cells is None:
            self.cells = np.empty(self.n_cells, dtype=np.int64)
        return self.cells


def scan_cells(shape, grid_origin, resolution, pose, angles, ranges, range_max,
               params=SensorModelParams(), updatable=None, scratch=None):
    """Flat indices (into an (H, W) grid) of the cells one scan marks as hit and as miss.

    Vectorised over all beams. Both index arrays are unique (in no particular order), disjoint
    (hits win) and contain only cells inside the grid and, when ``updatable`` (an (H, W) bool
    array, False for transparent cells) is given, only updatable cells. ``scratch`` is a
    :class:`Scratch` of the grid's size, reused between calls.
    """
    H, W = shape
    sx, sy, ex, ey, mx, my, is_return = _beam_geometry(grid_origin, resolution, pose, angles, ranges, range_max,
                                                       params)
    empty = np.zeros(0, dtype=np.int64)
    if ex.size == 0:
        return empty, empty
    work = (scratch.array if scratch is not None else np.empty(H * W, dtype=np.int32))
    col, row = raycasting.traverse(sx, sy, mx, my, with_beam=False)
    # every cell of a segment lies in the box spanned by its two ends: skip the test when inside
    lo_c, hi_c = math.floor(min(sx, mx.min())), math.floor(max(sx, mx.max()))
    lo_r, hi_r = math.floor(min(sy, my.min())), math.floor(max(sy, my.max()))
    if lo_c >= 0 and lo_r >= 0 and hi_c < W and hi_r < H:
        flat = row * W + col
    else:
        inside = (col >= 0) & (col < W) & (row >= 0) & (row < H)
        flat = row[inside] * W + col[inside]
    hc, hr = np.floor(ex[is_return]).astype(np.int64), np.floor(ey[is_return]).astype(np.int64)
    hin = (hc >= 0) & (hc < W) & (hr >= 0) & (hr < H)
    hit_all = hr[hin] * W + hc[hin]
    pos = np.arange(flat.size, dtype=np.int32)
    work[flat] = pos  # the last occurrence of each cell leaves its position...
    work[hit_all] = -1  # ...unless a beam ends there: hits win over misses
    misses = flat[work[flat] == pos]
    hits = _unique(hit_all, work)
    if updatable is not None:
        u = updatable.ravel()
        hits, misses = hits[u[hits]], misses[u[misses]]
    return hits, misses


def scan_cells_loop(shape, grid_origin, resolution, pose, angles, ranges, range_max,
                    params=SensorModelParams(), updatable=None):
    """The same as :func:`scan_cells`, one beam at a time in plain Python (the reference)."""
    return beam_cells_loop(shape, *_beam_geometry(grid_origin, resolution, pose, angles, ranges, range_max, params),
                           updatable)


def beam_cells_loop(shape, sx, sy, ex, ey, mx, my, is_return, updatable=None):
    """:func:`scan_cells_loop` from the beam geometry :func:`_beam_geometry` returns (start, return
    ends, ends of the cleared parts, which beams are returns; in cells): sorted hits and misses."""
    H, W = shape
    hits, crossed = set(), set()
    for b in range(ex.size):
        if is_return[b]:
            c, r = raycasting.traverse_loop(sx, sy, ex[b], ey[b])[-1]
            if 0 <= c < W and 0 <= r < H:
                hits.add(r * W + c)
        for c, r in raycasting.traverse_loop(sx, sy, mx[b], my[b]):
            if 0 <= c < W and 0 <= r < H:
                crossed.add(r * W + c)
    misses = crossed - hits
    if updatable is not None:
        u = updatable.ravel()
        hits = {i for i in hits if u[i]}
        misses = {i for i in misses if u[i]}
    return np.array(sorted(hits), dtype=np.int64), np.array(sorted(misses), dtype=np.int64)
