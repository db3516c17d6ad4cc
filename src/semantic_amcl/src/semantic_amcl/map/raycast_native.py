"""Native ray caster: :mod:`.raycast_march`'s exact algorithm one ray at a time, in C.

The kernel (``src/semantic_amcl_raycast.c``, built by catkin_make into
``libsemantic_amcl_raycast.so``, called through ctypes without the GIL) steps each ray on the
march caster's tables (row runs + octant safe jumps, built by the same code, each entry packed
into a uint32 by ``build_tables(packed=True)``: half the memory and a cheaper decode, 1.7x
faster than on the float64 entries; cached on disk), so it returns the reference's ranges up to
rounding without numpy's per-pass cost.
"""
import ctypes

import numpy as np

from birs_planner.native import load_library

from .raycast_march import build_tables, load_or_build, table_shape

_KERNEL_NAME = "libsemantic_amcl_raycast.so"


def _declare(lib):
    lib.sa_cast.restype = ctypes.c_int64
    lib.sa_cast.argtypes = [ctypes.c_int32, ctypes.c_int32, ctypes.c_void_p, ctypes.c_void_p,
                            ctypes.c_double, ctypes.c_double, ctypes.c_double, ctypes.c_int64, ctypes.c_void_p,
                            ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_double, ctypes.c_void_p]


class NativeCaster:
    """Class-aware exact ray casting in C; same interface as MarchCaster and ReferenceCaster."""

    name = "native"

    def __init__(self, smap, cache_dir=None):
        self.smap = smap
        self._lib = load_library(_KERNEL_NAME, "SEMANTIC_AMCL_RAYCAST_LIB", _declare)
        # cached packed: building the tables takes longer than loading them (0.13 s for
        # the sample building), and the kernel never needs the float64 ones
        self.table = np.ascontiguousarray(load_or_build(
            "native_tables_v1_" + smap.key, lambda: build_tables(smap.blocking, packed=True), cache_dir,
            table_shape(smap), np.uint32))
        # for the kernel's plain exact walk, should a ray ever run out of march steps
        self.blocking = np.ascontiguousarray(smap.blocking, dtype=np.uint8)
        self.last_fallbacks = 0  #: rays of the last cast that needed the plain walk

    def cast(self, x, y, angle, max_range):
        """Ranges (m) of rays from world points (x, y) along ``angle``; arrays broadcast together."""
        x, y, angle = (np.ascontiguousarray(a, dtype=np.float64) for a in np.broadcast_arrays(
            np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64), np.asarray(angle, dtype=np.float64)))
        ux, uy = np.cos(angle), np.sin(angle)
        out = np.empty(x.shape, dtype=np.float64)
        h, w = self.blocking.shape
        ox, oy = self.smap.origin
        self.last_fallbacks = self._lib.sa_cast(
            h, w, self.table.ctypes.data, self.blocking.ctypes.data, float(ox), float(oy),
            float(self.smap.resolution), x.size, x.ctypes.data, y.ctypes.data, ux.ctypes.data, uy.ctypes.data,
            float(max_range), out.ctypes.data)
        return out
