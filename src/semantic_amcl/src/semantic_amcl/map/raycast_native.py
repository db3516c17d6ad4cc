"""Native ray caster: :mod:`.raycast_march`'s exact algorithm one ray at a time, in C.

The kernel (``src/semantic_amcl_raycast.c``, built by catkin_make into
``libsemantic_amcl_raycast.so``, called through ctypes without the GIL) steps each ray on the
march caster's tables (row runs + octant safe jumps, each entry packed into a uint32 as
``build_tables(packed=True)`` does: half the memory and a cheaper decode, 1.7x faster than on
the float64 entries), so it returns the reference's ranges up to rounding without numpy's
per-pass cost. The kernel also builds those tables, entry for entry the same as numpy's
(`native_tables`): ~20x faster. On a large floor it still takes seconds (2.4 s for 12 M cells),
and the tables are 32 bytes a cell, so they are also kept on disk (`cached_native_tables`) and
mapped from there.
"""
import ctypes

import numpy as np

from birs_planner.common.cache_files import cached_array
from birs_planner.common.native import load_library

from .raycast_march import check_table_size, table_shape

_KERNEL_NAME = "libsemantic_amcl_raycast.so"


def _declare(lib):
    lib.sa_cast.restype = ctypes.c_int64
    lib.sa_cast.argtypes = [ctypes.c_int32, ctypes.c_int32, ctypes.c_void_p, ctypes.c_void_p,
                            ctypes.c_double, ctypes.c_double, ctypes.c_double, ctypes.c_int64, ctypes.c_void_p,
                            ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_double, ctypes.c_void_p]
    lib.sa_table_scratch.restype = ctypes.c_int64
    lib.sa_table_scratch.argtypes = [ctypes.c_int32, ctypes.c_int32]
    lib.sa_build_tables.restype = None
    lib.sa_build_tables.argtypes = [ctypes.c_int32, ctypes.c_int32, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p]


def kernel():
    """The loaded C kernel (ctypes library)."""
    return load_library(_KERNEL_NAME, "SEMANTIC_AMCL_RAYCAST_LIB", _declare)


def native_tables(blocking, lib=None):
    """``build_tables(blocking, packed=True)``, built by the C kernel: (8, Hp * Wp) uint32."""
    lib = lib or kernel()
    h, w = blocking.shape
    check_table_size(h, w)
    mask = np.ascontiguousarray(blocking, dtype=np.uint8)
    table = np.empty((8, (h + 2) * (w + 2)), dtype=np.uint32)
    scratch = np.empty(lib.sa_table_scratch(h, w), dtype=np.float64)
    lib.sa_build_tables(h, w, mask.ctypes.data, table.ctypes.data, scratch.ctypes.data)
    return table


#: Version of the table layout sa_build_tables writes, part of the cache file names.
TABLES_FORMAT = "native_tables_v1"
#: Cache files kept per directory (the most recently used): one per map a robot has used.
KEEP_CACHED_TABLES = 4


def cached_native_tables(smap, cache_dir, lib=None):
    """``native_tables(smap.blocking)``, kept as ``cache_dir/TABLES_FORMAT_<map key>.npy``.

    The file is memory-mapped (``cached_array``): a start skips the build, only the
    pages that rays touch become resident, and they are shared by every process on that map. The
    KEEP_CACHED_TABLES most recently used maps are kept."""
    lib = lib or kernel()
    return cached_array(cache_dir, TABLES_FORMAT, smap.key, lambda: native_tables(smap.blocking, lib),
                        table_shape(smap), np.uint32, KEEP_CACHED_TABLES)


class NativeCaster:
    """Class-aware exact ray casting in C; same interface as MarchCaster and ReferenceCaster.
    ``cache_dir``: keep the tables on disk (see cached_native_tables)."""

    name = "native"

    def __init__(self, smap, cache_dir=None):
        self.smap = smap
        self._lib = kernel()
        self.table = cached_native_tables(smap, cache_dir, self._lib)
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
