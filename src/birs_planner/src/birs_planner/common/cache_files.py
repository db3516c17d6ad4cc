"""Files of a disk cache: arrays built once and loaded (or memory-mapped) after that; the most
recently used entries are kept, the rest dropped.

Readers ``os.utime`` an entry when they use it, so its mtime says when it was last wanted.
"""
import hashlib
import os

import numpy as np

from birs_planner.common.atomic_file import replacing


def prune_least_recent(directory, prefix, suffix, keep):
    """Remove all but the ``keep`` most recently used files ``prefix*suffix`` of ``directory``
    (one another process still has open keeps its copy: the name goes, not the inode)."""
    entries = [os.path.join(directory, n) for n in os.listdir(directory) if n.startswith(prefix) and n.endswith(suffix)]
    entries.sort(key=os.path.getmtime, reverse=True)
    for old in entries[keep:]:
        try:
            os.unlink(old)
        except OSError:
            pass


def load_or_build(path_key, builder, cache_dir, shape, dtype, mmap_mode=None):
    """``builder()``, an array of ``shape`` and ``dtype``, cached as ``cache_dir/path_key.npy``
    (written atomically; an unreadable, stale or foreign file is rebuilt and replaced; a
    read-only cache directory only costs the rebuild next time).

    ``mmap_mode``: "r", the file is memory-mapped read-only instead of read; "c", copy-on-write
    (an array the caller may change without touching the file); also right after it was written
    (the built copy is then freed). Files are only ever replaced (a new inode), never rewritten
    in place, so a process mapping the old one keeps its bytes."""
    if not cache_dir:
        return builder()
    path = os.path.join(cache_dir, path_key + ".npy")
    try:
        value = np.load(path, mmap_mode=mmap_mode, allow_pickle=False)
        if value.shape == shape and value.dtype == dtype and value.flags.c_contiguous:
            return value
    except (OSError, ValueError):
        pass
    value = builder()
    try:
        os.makedirs(cache_dir, exist_ok=True)
        with replacing(path) as f:
            np.save(f, value, allow_pickle=False)
        return np.load(path, mmap_mode=mmap_mode, allow_pickle=False) if mmap_mode else value
    except (OSError, ValueError):
        return value


def key_of(*parts):
    """A cache entry's key: a short hex digest of the parts' reprs (e.g. a GridMap.digest() and
    the parameters a table is built with)."""
    return hashlib.blake2b(repr(parts).encode(), digest_size=16).hexdigest()


def cached_array(cache_dir, family, key, builder, shape, dtype, keep, mmap_mode="r"):
    """``load_or_build`` of ``cache_dir/family_key.npy``, marked as just used, keeping the
    ``keep`` most recently used files of that family (no cache_dir or key: just ``builder()``)."""
    if not cache_dir or not key:
        return builder()
    name = f"{family}_{key}"
    value = load_or_build(name, builder, cache_dir, shape, dtype, mmap_mode)
    try:
        os.utime(os.path.join(cache_dir, name + ".npy"))  # most recently used: kept by the pruning
        prune_least_recent(cache_dir, family + "_", ".npy", keep)
    except OSError:
        pass  # a read-only or vanished cache directory
    return value
