"""The merger's state on disk, so a respawned merger keeps its merged map and pending changes.

    snap = snapshot.take(merged, tracker, map_digest, session, reuse=snap)  # under the merger's lock: copies
    snapshot.write(snap, path)                                     # outside it: compress, atomic write
    why_not = snapshot.restore(path, merged, tracker, map_digest, session)

A snapshot holds the merged map's log-odds, hit/miss counts and observation times (numpy,
compressed) and the tracker's changes and cleared ids (JSON). It is restored only into a map over the same prior
(``map_digest``) and only within the same ``session``: the node keeps its session id on the
parameter server, which outlives a respawned node but not the ROS master, as ROS amcl keeps its
saved pose. A new launch therefore starts from the BIM prior and the database, not from the
previous day's scans.

A building of several storeys: one snapshot per storey (bim_map_merge.storeys), each with the
changes of its storey only (``storey`` of take; ChangeTracker.changes_on), so restoring one storey
never brings back an older version of another's changes.
"""
from dataclasses import dataclass
import json
import os
import zipfile

import numpy as np

from birs_planner import bim
from birs_planner.common.atomic_file import replacing

from .merged_map import OPTIONAL_ARRAYS, STATE_ARRAYS

FORMAT = 1
#: zlib level of the arrays: 1 writes a map 4x faster than numpy's default (6) for a file 1.5x
#: larger (the sample floor after 200 scans: 0.04 s and 0.43 MB against 0.17 s and 0.28 MB); the
#: merger writes one every few seconds, so time matters more than bytes. np.load reads any level.
COMPRESS_LEVEL = 1
_CHANGE_TIMES = ("first_seen", "last_seen")


@dataclass
class Snapshot:
    state: dict  #: MergedMap.state()
    changes: list  #: bim.MapChange
    cleared_ids: list
    map_digest: str
    session: str
    storey: str = None  #: the storey of the map (None: not said, a snapshot of one storey)


def take(merged, tracker, map_digest, session, reuse=None, storey=None, copy=True):
    """Copy what must survive a restart (cheap: call it with the merger's lock held). ``reuse``: the
    previous Snapshot, whose arrays are overwritten (a long-running merger allocates them once).
    ``storey``: the map's storey, whose changes alone are kept (None: all). ``copy=False``: the map's
    own arrays (see MergedMap.state), for a map no scan updates any more."""
    return Snapshot(merged.state(out=reuse.state if reuse else None, copy=copy), tracker.changes_on(storey),
                    tracker.cleared_on(storey), str(map_digest), str(session), storey)


def _change_to_json(c):
    return {"id": c.id, "kind": c.kind, "center": list(c.center), "size": list(c.size), "room_id": c.room_id,
            "cells": c.cells, "seen_by": list(c.seen_by), **{k: bim.format_time(getattr(c, k)) for k in _CHANGE_TIMES}}


def _change_from_json(d):
    times = {k: bim.parse_time(d[k], k) if d.get(k) else None for k in _CHANGE_TIMES}
    return bim.MapChange(id=str(d["id"]), kind=str(d["kind"]), center=tuple(float(v) for v in d["center"]),
                         size=tuple(float(v) for v in d["size"]), room_id=str(d["room_id"]), cells=int(d["cells"]),
                         seen_by=[str(r) for r in d.get("seen_by", [])], **times)  # absent before fleets


def write(snap, path):
    """Compress and write atomically (a kill mid-write leaves the previous snapshot), streaming to
    the file rather than building the compressed bytes in memory. ``path``: a file name, or a
    binary file object to write into (a storey kept in memory: io.BytesIO)."""
    if not isinstance(path, (str, bytes, os.PathLike)):
        return _write_to(snap, path)
    with replacing(path, mode=0o600) as f:
        _write_to(snap, f)


def _write_to(snap, f):
    meta = {"format": FORMAT, "map_digest": snap.map_digest, "session": snap.session, "storey": snap.storey,
            "scans": int(snap.state["scans"]), "touched": snap.state["touched"],
            "time_base": snap.state["time_base"], "observed_latest": snap.state["observed_latest"],
            "changes": [_change_to_json(c) for c in snap.changes], "cleared_ids": list(snap.cleared_ids)}
    arrays = {name: snap.state[name] for name in STATE_ARRAYS + OPTIONAL_ARRAYS if name in snap.state}
    arrays["meta"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    # what np.savez_compressed writes (one .npy member per array), at COMPRESS_LEVEL
    with zipfile.ZipFile(f, "w", compression=zipfile.ZIP_DEFLATED, compresslevel=COMPRESS_LEVEL) as z:
        for name, array in arrays.items():
            with z.open(name + ".npy", "w", force_zip64=True) as member:
                np.lib.format.write_array(member, np.asanyarray(array), allow_pickle=False)


def read(path, arrays=True):
    """The Snapshot at ``path`` (a file name or a binary file object); ValueError (saying what is
    wrong) for anything unreadable. ``arrays=False``: its changes only (the map's arrays are not
    read: its state is empty)."""
    name = getattr(path, "name", path)  # a file object kept in memory is named by its keeper
    try:
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(bytes(z["meta"]).decode())
            # observed_at is absent from snapshots written before it existed (MergedMap.restore)
            optional = ("observed_at",) + OPTIONAL_ARRAYS
            names = [n for n in STATE_ARRAYS + OPTIONAL_ARRAYS if n in z.files or n not in optional] if arrays else []
            state = {n: z[n] for n in names}
    except FileNotFoundError:
        raise
    except Exception as exc:  # OSError, KeyError, zipfile.BadZipFile, EOFError...: a damaged file
        raise ValueError(f"{name}: damaged merger snapshot ({exc.__class__.__name__}: {exc})") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise ValueError(f"{name}: merger snapshot format {meta.get('format') if isinstance(meta, dict) else '?'}, "
                         f"expected {FORMAT}")
    try:
        state["scans"] = int(meta["scans"])
        state["touched"] = meta["touched"]
        state["time_base"] = meta.get("time_base")
        state["observed_latest"] = meta.get("observed_latest", 0.0)
        changes = [_change_from_json(d) for d in meta["changes"]]
        cleared = [str(i) for i in meta["cleared_ids"]]
        storey = meta.get("storey")  # absent before storeys
        return Snapshot(state, changes, cleared, str(meta["map_digest"]), str(meta["session"]),
                        None if storey is None else str(storey))
    except (KeyError, TypeError, ValueError, bim.BuildingError) as exc:
        raise ValueError(f"{name}: damaged merger snapshot ({exc!r})") from None


def restore(path, merged, tracker, map_digest, session, storey=None):
    """Load the snapshot at ``path`` into ``merged`` and ``tracker`` (None: the map only). Returns
    None when restored, else why not (no file, another session, another prior, damaged): then
    nothing is changed. ``storey``: the map's; the changes restored are of it (ChangeTracker.restore)."""
    name = getattr(path, "name", path)
    try:
        snap = read(path)
    except FileNotFoundError:
        return f"no snapshot at {name}"
    except ValueError as exc:
        return str(exc)
    if snap.session != str(session):
        return f"{name} is from an earlier launch (session {snap.session}), not this one"
    if snap.map_digest != str(map_digest):
        return f"{name} was merged over another prior map (digest {snap.map_digest[:12]}…)"
    if storey is not None and snap.storey is not None and snap.storey != storey:
        return f"{name} is of storey {snap.storey}, not {storey}"
    try:
        merged.restore(snap.state)
    except ValueError as exc:
        return f"{name}: {exc}"
    if tracker is not None:
        tracker.restore(snap.changes, snap.cleared_ids, storey)
    return None
