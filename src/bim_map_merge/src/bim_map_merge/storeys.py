"""The merger's storeys: what it keeps of the storeys it is not on, and which scans it must not
merge around a storey switch. No ROS here.

The stack works on one storey at a time (the map server's /semantic_map names it). When it
changes, the merger keeps the storey it leaves aside and goes on with the new one: from what it
kept of it when it was there before, else from its BIM grid.

* :class:`KeptStoreys`: each storey's state is its snapshot (bim_map_merge.snapshot: the merged
  map, its observation times and counts, the storey's changes), written atomically to the
  storey's own file next to ``~snapshot_file`` (:func:`storey_file`). Nothing map-sized stays in
  memory for a storey left; without a file (no ``snapshot_file``, or its directory refuses the
  write) the compressed snapshot is kept in memory instead. The active storey's periodic snapshot
  (a respawn's) goes to the same file, so a respawned merger finds every storey of its launch.
* :class:`ScanGate`: a robot at a lift (its birs_msgs/LiftRequest active) is between storeys: its
  lidar may see the new storey while the map is still the old one, so its scans are not merged
  until the next storey switch or the end of the request. After a switch, scans stamped before
  it, or within ``settle`` s of it (the simulator, the localizer still on the old storey), are
  not merged either.
"""
import hashlib
import io
import os
import re

from . import snapshot


def storey_file(snapshot_file, storey):
    """The snapshot file of ``storey``: ``snapshot_file`` itself for a map of no storey (""),
    else ``<snapshot_file without .npz>.<storey>-<hash>.npz`` (the hash tells apart names that
    differ only in characters a file name cannot hold). "" without a ``snapshot_file``."""
    if not snapshot_file or not storey:
        return snapshot_file
    root, ext = os.path.splitext(snapshot_file)
    slug = re.sub(r"[^A-Za-z0-9_-]+", "_", storey).strip("_")[:40]
    digest = hashlib.sha1(storey.encode("utf-8")).hexdigest()[:8]
    return f"{root}.{slug}-{digest}{ext or '.npz'}"


class KeptStoreys:
    """The snapshots of the storeys a merger of launch ``session`` left (see the module docstring)."""

    def __init__(self, snapshot_file, session):
        self.snapshot_file = snapshot_file
        self.session = session
        self.in_memory = {}  #: storey -> its compressed snapshot, when it has no file

    def path(self, storey):
        return storey_file(self.snapshot_file, storey)

    def where(self, storey):
        """Where ``storey``'s state is kept, for the log."""
        if storey in self.in_memory:
            return f"memory ({len(self.in_memory[storey]) / 1e6:.1f} MB compressed)"
        return self.path(storey)

    def memory_bytes(self):
        """Bytes the storeys kept in memory hold (0 when every one has its file)."""
        return sum(len(data) for data in self.in_memory.values())

    def keep(self, storey, snap):
        """Keep ``snap`` (snapshot.take of ``storey``'s map) until the merger is back on it: in its
        file, else (no file, or the write failed: the OSError is returned) in memory."""
        path, failed = self.path(storey), None
        if path:
            try:
                snapshot.write(snap, path)
                self.in_memory.pop(storey, None)
                return None
            except OSError as exc:
                failed = exc
        buffer = io.BytesIO()
        snapshot.write(snap, buffer)
        self.in_memory[storey] = buffer.getvalue()
        return failed

    def _source(self, storey):
        if storey in self.in_memory:
            source = io.BytesIO(self.in_memory[storey])
            source.name = f"storey {storey} kept in memory"
            return source
        return self.path(storey)

    def restore(self, storey, merged, tracker, map_digest):
        """Continue ``storey`` from what was kept of it (the map into ``merged``, its changes into
        ``tracker``, None: the map only): None when restored, else why not (nothing kept, another
        launch, another prior...: then nothing is changed)."""
        source = self._source(storey)
        if not source:
            return "nothing kept of it (no snapshot file)"
        why_not = snapshot.restore(source, merged, tracker, map_digest, self.session, storey)
        if why_not is None:
            self.in_memory.pop(storey, None)  # the live map has it now
        return why_not

    def restore_changes(self, storeys, tracker):
        """The changes of each of ``storeys`` that this launch kept (a respawned merger: those not
        committed yet are committed with the others); the storeys whose changes were restored."""
        restored = []
        for storey in storeys:
            source = self._source(storey)
            if not source or (isinstance(source, str) and not os.path.exists(source)):
                continue
            try:
                snap = snapshot.read(source, arrays=False)
            except ValueError:
                continue  # damaged: that storey starts from the database's changes
            if snap.session == str(self.session) and snap.storey in (None, storey):
                tracker.restore(snap.changes, snap.cleared_ids, storey)
                restored.append(storey)
        return restored


class ScanGate:
    """Which robots' scans wait for a storey switch (see the module docstring). ``robots``: the
    fleet ([] = a lone robot: any lift request is its own); times in s on the scans' clock."""

    def __init__(self, robots=(), settle=0.5):
        self.robots = list(robots)
        self.settle = max(0.0, float(settle))
        self.at_lift = {}  #: robot ("" = the lone one) -> the lift it is at, for the log
        self.switched_at = None  #: time of the last storey switch

    def on_lift_request(self, robot, active, lift, from_storey, to_storey):
        """A birs_msgs/LiftRequest: the robot it gates ("" = the lone one), or None when it is not
        one this merger merges."""
        if self.robots and robot not in self.robots:
            return None
        key = robot if self.robots else ""
        if active:
            self.at_lift[key] = f"{lift} ({from_storey or '?'} -> {to_storey or '?'})"
        else:
            self.at_lift.pop(key, None)
        return key

    def storey_switched(self, now):
        """The map is of the new storey from ``now``: robots at a lift have arrived."""
        self.at_lift.clear()
        self.switched_at = None if now is None else float(now)

    def why_not(self, robot, stamp):
        """Why a scan of ``robot`` stamped ``stamp`` (s) is not merged, as (format, *args), or None."""
        if robot in self.at_lift:
            return ("not merged while %s is at lift %s: between storeys", robot or "the robot", self.at_lift[robot])
        if self.switched_at is not None and stamp is not None and stamp < self.switched_at + self.settle:
            return ("taken before the storey switch settled (%.1f s after it)", self.settle)
        return None
