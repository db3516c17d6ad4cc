"""Reference ray caster: an exact grid traversal, one ray at a time, in plain Python.

Amanatides & Woo, "A fast voxel traversal algorithm for ray tracing" (Eurographics 1987):
from the start point the ray visits *every* cell it passes through, in order, stepping to
whichever of the next vertical or horizontal cell boundary it reaches first. A ray that goes
exactly through a cell corner checks both cells beside the corner too (supercover), so it
can never slip between two diagonal neighbours. That is the point of this caster: plain
Bresenham (ROS amcl's ``map_calc_range``) steps diagonally through such corners and, on a map
with one-pixel walls drawn at an angle (the Willow Garage map), passes through the wall on
about one beam in six.

The returned range is the distance along the ray at which it *enters* the first blocking cell
(the wall's surface, not a cell centre), or ``max_range`` when there is none within it.
Semantics shared with :mod:`.raycast_march` (see :mod:`.sensor_map`): a ray starting in a
blocking cell reads 0, a ray starting outside the grid or leaving it reads ``max_range``.

Slow (about 10^4 - 10^5 rays per second) and simple enough to check by eye: it is the
ground truth of the tests, generates the synthetic scans, and is what the fast caster is
measured against in ``bench/raycast.py``.
"""
import math

import numpy as np


def cast_ray(smap, x, y, angle, max_range):
    """Range (m) of one beam from world point (x, y) along ``angle`` (rad) in a SensorMap."""
    return _Traversal.of(smap).cast(x, y, angle, max_range)


class _Traversal:
    _last = (None, None)

    def __init__(self, smap):
        self.height, self.width = smap.shape
        self.cells = smap.blocking.astype(np.uint8).tobytes()  # row-major, 1 = blocking
        self.res = float(smap.resolution)
        self.ox, self.oy = float(smap.origin[0]), float(smap.origin[1])

    @classmethod
    def of(cls, smap):
        key, trav = cls._last
        if key is not smap:
            trav = cls(smap)
            cls._last = (smap, trav)
        return trav

    def cast(self, x, y, angle, max_range):
        W, H, cells = self.width, self.height, self.cells
        gx = (x - self.ox) / self.res
        gy = (y - self.oy) / self.res
        if not (math.isfinite(gx) and math.isfinite(gy) and math.isfinite(angle)):
            return float(max_range)
        col, row = math.floor(gx), math.floor(gy)
        if not (0 <= col < W and 0 <= row < H):
            return float(max_range)
        if cells[row * W + col]:
            return 0.0
        reach = max_range / self.res
        dx, dy = math.cos(angle), math.sin(angle)
        sx = 1 if dx > 0 else -1
        sy = 1 if dy > 0 else -1
        # ray parameter t (in cells) at the next vertical / horizontal boundary, and per cell
        if dx != 0.0:
            tx = ((col + 1 - gx) if dx > 0 else (gx - col)) / abs(dx)
            ddx = 1.0 / abs(dx)
        else:
            tx = ddx = math.inf
        if dy != 0.0:
            ty = ((row + 1 - gy) if dy > 0 else (gy - row)) / abs(dy)
            ddy = 1.0 / abs(dy)
        else:
            ty = ddy = math.inf
        while True:
            if tx < ty:
                t = tx
                col += sx
                tx += ddx
            elif ty < tx:
                t = ty
                row += sy
                ty += ddy
            else:  # exactly through a corner: the two cells beside it count too (supercover)
                t = tx
                if t >= reach:
                    return float(max_range)
                for c, r in ((col + sx, row), (col, row + sy)):
                    if 0 <= c < W and 0 <= r < H and cells[r * W + c]:
                        return t * self.res
                col += sx
                row += sy
                tx += ddx
                ty += ddy
            if t >= reach:
                return float(max_range)
            if not (0 <= col < W and 0 <= row < H):
                return float(max_range)
            if cells[row * W + col]:
                return t * self.res


class ReferenceCaster:
    """Casts arrays of rays with :func:`cast_ray`, one Python loop iteration per ray.

    Same interface as :class:`~semantic_amcl.map.raycast_march.MarchCaster`."""

    name = "reference"

    def __init__(self, smap):
        self.smap = smap
        self._trav = _Traversal(smap)

    def cast(self, x, y, angle, max_range):
        """Ranges (m) of rays from world points (x, y) along ``angle``; arrays broadcast together."""
        x, y, angle = np.broadcast_arrays(np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64),
                                          np.asarray(angle, dtype=np.float64))
        cast = self._trav.cast
        out = np.fromiter((cast(a, b, c, max_range) for a, b, c in zip(x.ravel().tolist(), y.ravel().tolist(),
                                                                         angle.ravel().tolist())),
                          dtype=np.float64, count=x.size)
        return out.reshape(x.shape)
