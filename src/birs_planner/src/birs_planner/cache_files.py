"""Files of a disk cache: keep the most recently used, drop the rest.

Readers ``os.utime`` an entry when they use it, so its mtime says when it was last wanted.
"""
import os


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
