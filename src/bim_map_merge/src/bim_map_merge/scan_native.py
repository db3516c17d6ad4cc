"""Native scan update: :func:`inverse_sensor_model.scan_cells` in C.

The kernel (``src/bim_map_merge_scan.c``, built by catkin_make into
``libbim_map_merge_scan.so``, called through ctypes without the GIL) walks every beam cell by
cell with :func:`raycasting.traverse_loop`'s arithmetic, so it gives exactly the cells of the
per-beam reference :func:`inverse_sensor_model.scan_cells_loop`, and deduplicates them with
per-call stamps in the :class:`inverse_sensor_model.Scratch` (no clearing per scan). About 4x
less CPU than the vectorised numpy path (bench/merge.py; ~1 ms for a 720-beam scan of the
sample building), of which the beam geometry (numpy, shared with the other paths) is ~15 %.
"""
import ctypes

import numpy as np

from birs_planner.common.native import load_library

from .inverse_sensor_model import Scratch, SensorModelParams, _beam_geometry

_KERNEL_NAME = "libbim_map_merge_scan.so"
_BAD_ARGUMENT = 1


def _declare(lib):
    lib.bim_scan_cells.restype = ctypes.c_int
    lib.bim_scan_cells.argtypes = [
        ctypes.c_int64, ctypes.c_int64, ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int64,
        ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p,
        ctypes.c_void_p, ctypes.c_int32, ctypes.c_void_p, ctypes.POINTER(ctypes.c_int64),
        ctypes.POINTER(ctypes.c_int64)]


def kernel():
    """The loaded C kernel (ctypes library); RuntimeError if it was not built."""
    return load_library(_KERNEL_NAME, "BIM_MAP_MERGE_SCAN_LIB", _declare)


def scan_cells_native(shape, grid_origin, resolution, pose, angles, ranges, range_max,
                      params=SensorModelParams(), updatable=None, scratch=None):
    """:func:`inverse_sensor_model.scan_cells` (same arguments and result: unique, disjoint int64
    hit and miss flat indices, in no particular order), computed by the C kernel."""
    geometry = _beam_geometry(grid_origin, resolution, pose, angles, ranges, range_max, params)
    return beam_cells_native(shape, *geometry, updatable=updatable, scratch=scratch)


def beam_cells_native(shape, sx, sy, ex, ey, mx, my, is_return, updatable=None, scratch=None):
    """:func:`inverse_sensor_model.beam_cells_loop` in C: (hits, misses) from the beam geometry
    (cell coordinates), unordered."""
    H, W = (int(n) for n in shape)
    n_cells = H * W
    scratch = scratch if scratch is not None else Scratch(n_cells)
    if scratch.n_cells != n_cells:  # the kernel writes one mark per grid cell
        raise ValueError(f"scratch of {scratch.n_cells} cells for a {H} x {W} grid")
    if updatable is not None:
        updatable = np.ascontiguousarray(updatable, dtype=bool)
        if updatable.size != n_cells:
            raise ValueError(f"updatable mask of {updatable.size} cells for a {H} x {W} grid")
    ex, ey, mx, my = (np.ascontiguousarray(a, dtype=np.float64).ravel() for a in (ex, ey, mx, my))
    is_return = np.ascontiguousarray(is_return, dtype=bool).ravel()
    if not ex.size == ey.size == mx.size == my.size == is_return.size:
        raise ValueError("beam geometry arrays of different lengths")
    marks, stamp = scratch.next_stamp()
    cells = scratch.cell_buffer()
    n_hits, n_misses = ctypes.c_int64(), ctypes.c_int64()
    rc = kernel().bim_scan_cells(
        H, W, updatable.ctypes.data if updatable is not None else None, float(sx), float(sy), ex.size,
        ex.ctypes.data, ey.ctypes.data, mx.ctypes.data, my.ctypes.data, is_return.ctypes.data,
        marks.ctypes.data, stamp, cells.ctypes.data, ctypes.byref(n_hits), ctypes.byref(n_misses))
    if rc == _BAD_ARGUMENT:
        raise ValueError(f"scan geometry out of range for the native kernel (cell coordinates must be within "
                         f"+-2^52 of the origin; start {sx}, {sy})")
    if rc:
        raise RuntimeError(f"bim_scan_cells failed ({rc})")
    h, m = n_hits.value, n_misses.value
    # copies: the buffer is the next call's
    return cells[:h].copy(), cells[h:h + m].copy()
