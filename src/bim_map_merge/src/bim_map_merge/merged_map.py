"""The merged map: the BIM grid as a log-odds prior, updated scan by scan.

    from bim_map_merge.merged_map import MergedMap
    merged = MergedMap(bim_grid)                       # birs_planner.grid.gridmap.GridMap
    merged.integrate_scan((x, y, yaw), angles, ranges, range_max)
    grid = merged.to_gridmap()                         # trinary occupancy, BIM classes

Besides the log-odds, the map counts per cell how many scans hit it and how many crossed it
(at most one of either per scan); change detection uses those counts as evidence thresholds.
It also keeps when each cell was last observed (hit or crossed), so the laser coverage of a
room since any moment (a mission's start) can be asked for (bim_map_merge.coverage).
"""
from dataclasses import astuple

import numpy as np

from birs_planner.common.cache_files import cached_array, key_of
from birs_planner.grid.gridmap import GridMap

from . import inverse_sensor_model as ism
from . import scan_native
from .log_odds import LogOddsParams, prior_log_odds, probability, to_occupancy


#: Hits and misses per cell are uint16 counts that stop at this (2 bytes a cell each: the
#: detectors only ask for a few, or for none at all).
COUNT_MAX = np.iinfo(np.uint16).max
#: Disk cache of BIM priors (log-odds grids), the most recent few kept.
PRIOR_FORMAT = "merger_prior_v1"
KEEP_CACHED_PRIORS = 4
#: The arrays a snapshot keeps (MergedMap.state).
STATE_ARRAYS = ("log_odds", "hits", "misses", "observed_at")
#: Kept too when the map has it: which fleet robots observed each cell (absent for a lone robot).
OPTIONAL_ARRAYS = ("observed_by",)
#: ``observed_at`` of a cell no scan has reached.
NEVER = np.float32(-1.0)
#: Robots of a fleet whose observations each cell keeps apart (one bit each of a uint8).
MAX_TAGGED_ROBOTS = 8


class MergedMap:
    """Log-odds occupancy over a BIM grid (same geometry, classes and class names).

    ``cache_dir``: the prior log-odds grid is kept there, keyed by the grid's content and the
    log-odds parameters, and mapped copy-on-write (scans change this map's pages only)."""

    def __init__(self, prior_grid, log_odds_params=LogOddsParams(), sensor_params=ism.SensorModelParams(),
                 cache_dir=None, robots=()):
        """``robots``: a fleet's names (at most MAX_TAGGED_ROBOTS): each cell then keeps which of them
        observed it (``observed_by``, one bit each), so a change says who saw it."""
        self.prior = prior_grid
        self.params = log_odds_params
        self.sensor = sensor_params
        self.resolution = float(prior_grid.resolution)
        self.origin = tuple(prior_grid.origin)
        self.shape = prior_grid.occupancy.shape
        key = key_of(PRIOR_FORMAT, prior_grid.digest(), astuple(log_odds_params)) if cache_dir else ""
        self.log_odds = cached_array(cache_dir, PRIOR_FORMAT, key,
                                     lambda: prior_log_odds(prior_grid.occupancy, log_odds_params), self.shape,
                                     np.float32, KEEP_CACHED_PRIORS, mmap_mode="c")
        self.hits = np.zeros(self.shape, dtype=np.uint16)
        self.misses = np.zeros(self.shape, dtype=np.uint16)
        #: Seconds from ``time_base`` (the first stamped scan) to the last scan that observed each
        #: cell; NEVER where none did. float32: 1 s steps only after 190 days of merging.
        self.observed_at = np.full(self.shape, NEVER, dtype=np.float32)
        self.time_base = None
        self.observed_latest = 0.0  #: the latest scan's time on that scale
        if len(robots) > MAX_TAGGED_ROBOTS:
            raise ValueError(f"at most {MAX_TAGGED_ROBOTS} robots are kept per cell, got {len(robots)}")
        self.robots = list(robots)
        #: bit k set: robots[k] observed the cell (None for a lone robot: no memory spent)
        self.observed_by = np.zeros(self.shape, dtype=np.uint8) if self.robots else None
        names = list(prior_grid.class_names)
        unknown = [c for c in sensor_params.transparent_classes if c not in names]
        if unknown:
            raise ValueError(f"transparent class(es) {unknown} not among the map's classes {names}")
        transparent = [names.index(c) for c in sensor_params.transparent_classes]
        #: False where no beam may update the cell (transparent material, e.g. glass).
        self.updatable = ~np.isin(prior_grid.classes, transparent)
        self.scans = 0
        #: Bounding box (row0, row1, col0, col1), end exclusive, of every cell updated so far.
        self.touched = None
        self._scratch = ism.Scratch(self.log_odds.size)
        self._l_hit = np.float32(log_odds_params.l_hit)
        self._l_miss = np.float32(log_odds_params.l_miss)
        self._l_min = np.float32(log_odds_params.l_min)
        self._l_max = np.float32(log_odds_params.l_max)

    # -- updates -------------------------------------------------------------------------------
    def scan_cells(self, pose, angles, ranges, range_max, method="native"):
        """(hits, misses) flat cell indices of one scan; ``method`` "native" (the C kernel), "fast"
        (numpy) or "loop" (plain Python, the reference): all give the same cells. "native" raises
        RuntimeError when the kernel was not built (make setup)."""
        if method == "native":
            fn, kwargs = scan_native.scan_cells_native, {"scratch": self._scratch}
        elif method == "fast":
            fn, kwargs = ism.scan_cells, {"scratch": self._scratch}
        elif method == "loop":
            fn, kwargs = ism.scan_cells_loop, {}
        else:
            raise ValueError(f"unknown scan update method {method!r} (known: native, fast, loop)")
        return fn(self.shape, self.origin, self.resolution, pose, angles, ranges, range_max,
                  self.sensor, self.updatable, **kwargs)

    def integrate_scan(self, pose, angles, ranges, range_max, method="native", stamp=None, robot=None):
        """L <- clamp(L + l_hit) at hit cells, clamp(L + l_miss) at miss cells. Returns (n_hits, n_misses).

        ``pose`` is the laser's (x, y, yaw) in the map frame; ``angles`` the beam angles in the
        laser frame (radians), ``ranges`` metres; ``stamp`` the scan's time (s; None: that of the
        previous scan); ``method`` as for :meth:`scan_cells`. Raises ValueError for mismatched or
        non-finite pose input; individual bad readings are ignored (see inverse_sensor_model).
        """
        hits, misses = self.scan_cells(pose, angles, ranges, range_max, method)
        self.apply(hits, misses, stamp)
        if self.observed_by is not None and robot in self.robots:
            bit = np.uint8(1 << self.robots.index(robot))
            seen = self.observed_by.reshape(-1)
            seen[hits] |= bit
            seen[misses] |= bit
        return hits.size, misses.size

    def seconds_since_base(self, stamp):
        """``stamp`` (s) on the ``observed_at`` scale; the first stamp seen becomes its zero."""
        if stamp is None:
            return self.observed_latest
        if self.time_base is None:
            self.time_base = float(stamp)
        return self._on_scale(stamp)

    def _on_scale(self, t):
        return max(0.0, float(t) - self.time_base)

    def apply(self, hits, misses, stamp=None):
        """Apply one scan's unique hit and miss cells (flat indices), observed at ``stamp`` (s)."""
        t = self.seconds_since_base(stamp)
        self.observed_latest = max(self.observed_latest, t)
        seen = self.observed_at.reshape(-1)
        seen[hits] = t
        seen[misses] = t
        L = self.log_odds.reshape(-1)
        if hits.size:
            L[hits] = np.minimum(L[hits] + self._l_hit, self._l_max)
            _count(self.hits, hits)
        if misses.size:
            L[misses] = np.maximum(L[misses] + self._l_miss, self._l_min)
            _count(self.misses, misses)
        self.scans += 1
        if hits.size or misses.size:
            cells = np.concatenate([hits, misses])
            rows, cols = np.divmod(cells, self.shape[1])
            box = (int(rows.min()), int(rows.max()) + 1, int(cols.min()), int(cols.max()) + 1)
            if self.touched is None:
                self.touched = box
            else:
                t = self.touched
                self.touched = (min(t[0], box[0]), max(t[1], box[1]), min(t[2], box[2]), max(t[3], box[3]))

    # -- views ---------------------------------------------------------------------------------
    def probabilities(self):
        return probability(self.log_odds)

    def occupancy(self):
        """Trinary int8 occupancy (0 free, 100 occupied, -1 unknown) by the params' thresholds."""
        return to_occupancy(self.log_odds, self.params)

    def observed(self):
        """Cells some scan has hit or crossed."""
        return self.observed_at >= 0

    def observed_since_threshold(self, since):
        """The ``observed_at`` value from which a cell was observed at or after time ``since`` (s;
        None = ever)."""
        return 0.0 if since is None or self.time_base is None else self._on_scale(since)

    def to_gridmap(self):
        """The merged map as a GridMap: merged occupancy; BIM classes, set to 0 ("free"/unidentified)
        where the scans contradict the BIM (occupied where it said free, or the reverse)."""
        occ = self.occupancy()
        classes = self.prior.classes.copy()
        bim_occ = self.prior.occupancy >= 50
        contradicted = (bim_occ & (occ == 0)) | (~bim_occ & (occ == 100))
        classes[contradicted] = 0
        return GridMap(occ, self.resolution, self.origin, classes, list(self.prior.class_names),
                       self.prior.origin_yaw)

    def robots_observing(self, bbox):
        """Names of the robots that observed any cell of ``bbox`` (row0, row1, col0, col1, end
        exclusive), in fleet order; [] for a lone robot."""
        if self.observed_by is None:
            return []
        r0, r1, c0, c1 = bbox
        bits = int(np.bitwise_or.reduce(self.observed_by[r0:r1, c0:c1], axis=None)) if r1 > r0 and c1 > c0 else 0
        return [name for k, name in enumerate(self.robots) if bits & (1 << k)]

    def state(self, out=None, copy=True):
        """A copy of what the scans added (for a snapshot): log_odds, hits, misses, observed_at,
        observed_by (a fleet's), scans, touched.

        ``out``: an earlier state() to copy into (its arrays are reused when their shapes fit), so
        periodic snapshots do not allocate three map-sized arrays each time. ``copy=False``: the
        map's own arrays, for a map nothing updates any more (a storey left: no copy at the switch)."""
        arrays = {}
        for name in STATE_ARRAYS + OPTIONAL_ARRAYS:
            mine, buf = getattr(self, name), (out or {}).get(name)
            if mine is None:
                continue
            if not copy:
                arrays[name] = mine
            elif isinstance(buf, np.ndarray) and buf.shape == mine.shape and buf.dtype == mine.dtype:
                np.copyto(buf, mine)
                arrays[name] = buf
            else:
                arrays[name] = mine.copy()
        return {**arrays, "scans": self.scans, "touched": self.touched, "time_base": self.time_base,
                "observed_latest": self.observed_latest}

    def restore(self, state):
        """Continue from :meth:`state` of a map over the same prior. ValueError if it does not fit."""
        if "observed_at" not in state:  # a snapshot from before observation times: all at time 0
            state = {**state, "observed_at": np.where((np.asarray(state["hits"]) > 0)
                                                      | (np.asarray(state["misses"]) > 0), 0.0, NEVER)
                     .astype(np.float32), "time_base": None}
        for name in STATE_ARRAYS:
            value = np.asarray(state[name])
            mine = getattr(self, name)
            # counts of any unsigned width (snapshots before uint16 counts hold uint32)
            fits = value.dtype == mine.dtype or (name in ("hits", "misses") and value.dtype.kind == "u")
            if value.shape != mine.shape or not fits:
                raise ValueError(f"snapshot {name} is {value.dtype} {value.shape}, the map {mine.dtype} {mine.shape}")
        for name in ("log_odds", "observed_at"):
            if not np.isfinite(state[name]).all():
                raise ValueError(f"snapshot {name} are not all finite")
        self.log_odds[...] = np.clip(state["log_odds"], self._l_min, self._l_max)
        self.hits[...] = np.minimum(state["hits"], COUNT_MAX)
        self.misses[...] = np.minimum(state["misses"], COUNT_MAX)
        self.observed_at[...] = np.maximum(state["observed_at"], NEVER)
        seen_by = state.get("observed_by")
        if self.observed_by is not None and seen_by is not None and np.shape(seen_by) == self.shape \
                and np.asarray(seen_by).dtype == np.uint8:
            self.observed_by[...] = seen_by  # else (a lone robot now, or none kept) nobody is named
        base = state.get("time_base")
        self.time_base = None if base is None else float(base)
        self.observed_latest = float(state.get("observed_latest") or 0.0)
        self.scans = int(state["scans"])
        touched = state["touched"]
        self.touched = None if touched is None else tuple(int(v) for v in touched)

    def reset(self):
        """Back to the BIM prior (forget every scan)."""
        self.log_odds[...] = prior_log_odds(self.prior.occupancy, self.params)  # not kept: 4 bytes a cell
        self.hits[...] = 0
        self.misses[...] = 0
        self.observed_at[...] = NEVER
        self.time_base = None
        self.observed_latest = 0.0
        self.scans = 0
        self.touched = None


def _count(counts, cells):
    """One more at each of ``cells`` (unique flat indices), stopping at COUNT_MAX."""
    flat = counts.reshape(-1)
    flat[cells] = np.minimum(flat[cells], COUNT_MAX - 1) + 1
