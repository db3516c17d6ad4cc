"""Finding the small C kernels catkin_make builds (libbirs_astar.so, libsemantic_amcl_raycast.so).

They land in the devel space's lib/ (or an install's lib/), which devel/setup.bash puts on
LD_LIBRARY_PATH and CMAKE_PREFIX_PATH; from a source checkout that was built but not sourced
(pytest on the tree) the workspace's devel/lib is found from this file's location.
"""
import ctypes
import os
import pathlib

_loaded = {}


def load_library(filename, env_var, configure):
    """ctypes.CDLL of ``filename`` (``env_var`` may name the file explicitly), passed once to
    ``configure(lib)`` to declare its functions. CDLL releases the GIL during calls.
    Raises RuntimeError saying where it looked and how to build it."""
    key = (filename, os.environ.get(env_var, ""))
    if key in _loaded:
        return _loaded[key]
    here = pathlib.Path(__file__).resolve()
    dirs = [d for d in os.environ.get("LD_LIBRARY_PATH", "").split(os.pathsep) if d]
    dirs += [os.path.join(p, "lib") for p in os.environ.get("CMAKE_PREFIX_PATH", "").split(os.pathsep) if p]
    if len(here.parents) > 5:  # <ws>/src/birs_planner/src/birs_planner/common/native.py
        dirs.append(str(here.parents[5] / "devel" / "lib"))
    candidates = ([os.environ[env_var]] if os.environ.get(env_var) else []) + [os.path.join(d, filename) for d in dirs]
    for path in candidates:
        if os.path.isfile(path):
            lib = ctypes.CDLL(path)
            configure(lib)
            _loaded[key] = lib
            return lib
    raise RuntimeError(f"C kernel {filename} not found (looked in: {', '.join(candidates) or 'nothing'}); "
                       f"build the workspace with 'make setup' (catkin_make) or set {env_var}")


def release_free_heap():
    """Give the free pages of the C heap back to the system (glibc's ``malloc_trim``); returns
    whether any were.

    A node's start-up leaves several MiB freed but still resident: libxml2's parse of the
    model, pybullet's set-up, numpy's temporaries while a grid or a costmap is built. glibc
    returns only the top of its heap by itself, so a node calls this once such work is done
    (a few ms). A no-op where the C library has no malloc_trim."""
    global _libc
    if _libc is None:
        try:
            _libc = ctypes.CDLL(None)
            _libc.malloc_trim.argtypes, _libc.malloc_trim.restype = [ctypes.c_size_t], ctypes.c_int
        except (OSError, AttributeError):
            _libc = False
    return bool(_libc and _libc.malloc_trim(0))


_libc = None  # the C library with malloc_trim, False without, None until first asked
