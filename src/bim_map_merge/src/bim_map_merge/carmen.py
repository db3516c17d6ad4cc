"""Reader of CARMEN laser logs (``.log`` or ``.log.gz``), e.g. the Radish Intel / Freiburg 079 logs.

    from bim_map_merge import carmen
    log = carmen.read("intel-corrected.log.gz")
    log.poses        # (N, 3) laser pose x, y, theta per scan (map frame, metres / radians)
    log.ranges       # (N, K) metres; >= log.no_return_range means "no return"
    log.angles       # (K,) beam angles in the laser frame, radians
    log.timestamps   # (N,) ipc_timestamp, seconds, in file order (not necessarily increasing)
    poses, ranges, angles, timestamps = carmen.read_arrays("intel-corrected.log.gz")

Only ``FLASER`` lines are scans (old CARMEN format)::

    FLASER num_readings r_1 .. r_n x y theta odom_x odom_y odom_theta ipc_timestamp ipc_hostname logger_timestamp

``x y theta`` is the laser pose; in the "corrected" Radish logs it equals the odometry fields and
is the scan-matched pose, i.e. ground truth. Beam i points at ``-90 deg + i * increment``
(CARMEN's ``start_angle = -M_PI/2``): the increment is ``laser_front_laser_resolution`` (degrees)
from a ``PARAM`` line when present, else CARMEN's guess from the beam count (180/181 -> 1 deg,
360/361 -> 0.5 deg, 400/401 -> 0.25 deg, otherwise 180 deg / (n - 1)).

Quirks of real logs this reader tolerates: timestamps that go backwards (kept in file order;
``log.non_monotonic`` counts them), the SICK "no return" value ~81.9 m (kept as is: anything at
or above ``no_return_range`` is a no-return for the mapper), ``#`` comments, blank lines and
every other message type (ODOM, NEFF, PARAM, ROBOTLASER1, ...; counted in ``log.other_lines``).

Malformed FLASER lines (too few or too many fields, a non-number, a beam count different from
the first scan's, a non-finite pose) are **skipped and counted** in ``log.skipped`` with the line
number and reason of each in ``log.problems``, so one corrupt line in a 2 MB log does not lose the
log; but more than ``max_bad_lines`` of them, or no valid scan at all, is a
:class:`CarmenError` naming the file, the first bad line's number and what was wrong.
"""
from dataclasses import dataclass, field
import gzip
import math
import os
from typing import List, Tuple

import numpy as np


class CarmenError(ValueError):
    """A CARMEN log that cannot be read; the message names the file (and line) and the problem."""


#: Default of :func:`read`: readings at or above this many metres are no-returns (SICK reports
#: ~81.9 m when nothing reflected; real returns of the LMS 200 in these logs stay below ~50 m).
NO_RETURN_RANGE = 80.0


@dataclass(eq=False)
class CarmenLog:
    path: str
    poses: np.ndarray  #: (N, 3) float64 laser x, y, theta
    ranges: np.ndarray  #: (N, K) float32 metres
    angles: np.ndarray  #: (K,) float64 radians, laser frame
    timestamps: np.ndarray  #: (N,) float64 ipc_timestamp seconds, file order
    line_numbers: np.ndarray  #: (N,) int, 1-based line of each scan in the file
    no_return_range: float = NO_RETURN_RANGE
    params: dict = field(default_factory=dict)  #: PARAM name -> value (text), last one wins
    skipped: int = 0  #: malformed FLASER lines skipped
    problems: List[Tuple[int, str]] = field(default_factory=list)  #: (line, reason) of the first few
    other_lines: dict = field(default_factory=dict)  #: message type -> count of non-FLASER lines
    non_monotonic: int = 0  #: scans whose timestamp is below the previous scan's

    def __len__(self):
        return self.poses.shape[0]

    @property
    def n_beams(self):
        return self.angles.size

    @property
    def angle_increment(self):
        return float(self.angles[1] - self.angles[0]) if self.angles.size > 1 else 0.0

    def scans(self):
        """Iterate (pose, ranges) pairs."""
        for i in range(len(self)):
            yield self.poses[i], self.ranges[i]

    def summary(self):
        return (f"{os.path.basename(self.path)}: {len(self)} scans of {self.n_beams} beams "
                f"({math.degrees(self.angles[0]):.1f} to {math.degrees(self.angles[-1]):.1f} deg, "
                f"step {math.degrees(self.angle_increment):.2f} deg), {self.skipped} malformed lines skipped, "
                f"{self.non_monotonic} timestamps out of order")


def guess_angle_increment(n_beams):
    """CARMEN's ``carmen_laser_guess_angle_increment`` (radians) for a beam count."""
    if n_beams in (180, 181):
        return math.pi / 180.0
    if n_beams in (360, 361):
        return math.pi / 360.0
    if n_beams in (400, 401):
        return math.pi / 720.0
    return math.pi / max(n_beams - 1, 1)


def beam_angles(n_beams, params=None):
    """Beam angles of an n-beam FLASER scan: -90 deg + i * increment (see the module docstring)."""
    inc = None
    if params and "laser_front_laser_resolution" in params:
        try:
            inc = math.radians(float(params["laser_front_laser_resolution"]))
        except ValueError:
            inc = None
        if inc is not None and not (0 < inc and inc * (n_beams - 1) <= 2 * math.pi + 1e-9):
            inc = None  # a resolution the beam count contradicts: fall back to the guess
    if inc is None:
        inc = guess_angle_increment(n_beams)
    return -math.pi / 2.0 + inc * np.arange(n_beams, dtype=np.float64)


def _open_text(path):
    with open(path, "rb") as f:
        magic = f.read(2)
    if magic == b"\x1f\x8b":
        return gzip.open(path, "rt", encoding="latin-1", newline=None)
    return open(path, "rt", encoding="latin-1", newline=None)


def read(path, max_bad_lines=10, no_return_range=NO_RETURN_RANGE, max_problems_kept=20):
    """Read a CARMEN log; see the module docstring. Raises :class:`CarmenError` on bad input."""
    path = str(path)
    if not os.path.exists(path):
        raise CarmenError(f"{path}: no such file")
    if os.path.isdir(path):
        raise CarmenError(f"{path}: is a directory, expected a CARMEN log (.log or .log.gz)")
    poses, ranges, stamps, lines = [], [], [], []
    params, other, problems = {}, {}, []
    skipped = 0
    n_beams = None
    first_bad = None
    n_lines = 0
    try:
        with _open_text(path) as f:
            for lineno, line in enumerate(f, start=1):
                n_lines = lineno
                tokens = line.split()
                if not tokens or tokens[0].startswith("#"):
                    continue
                kind = tokens[0]
                if kind == "PARAM":
                    if len(tokens) >= 3:
                        params[tokens[1]] = tokens[2]
                    other[kind] = other.get(kind, 0) + 1
                    continue
                if kind != "FLASER":
                    other[kind] = other.get(kind, 0) + 1
                    continue
                reason = None
                try:
                    n = int(tokens[1]) if len(tokens) > 1 else -1
                except ValueError:
                    n = -1
                    reason = f"beam count {tokens[1]!r} is not an integer"
                if reason is None and n <= 0:
                    reason = "missing or non-positive beam count"
                elif reason is None and len(tokens) != n + 11:
                    reason = f"{len(tokens)} fields, expected {n + 11} for {n} beams"
                elif reason is None and n_beams is not None and n != n_beams:
                    reason = f"{n} beams, the log's first scan has {n_beams}"
                if reason is None:
                    try:
                        values = np.array(tokens[2:2 + n + 3] + [tokens[2 + n + 6]], dtype=np.float64)
                    except ValueError:
                        bad = next(t for t in tokens[2:2 + n + 3] + [tokens[2 + n + 6]] if not _is_float(t))
                        reason = f"{bad!r} is not a number"
                if reason is None:
                    pose = values[n:n + 3]
                    if not np.all(np.isfinite(pose)):
                        reason = f"non-finite pose {tokens[2 + n:2 + n + 3]}"
                if reason is not None:
                    skipped += 1
                    if first_bad is None:
                        first_bad = (lineno, reason)
                    if len(problems) < max_problems_kept:
                        problems.append((lineno, reason))
                    continue
                n_beams = n
                ranges.append(values[:n])
                poses.append(pose)
                stamps.append(values[n + 3])
                lines.append(lineno)
    except (OSError, EOFError, gzip.BadGzipFile) as exc:
        raise CarmenError(f"{path}: cannot read ({exc})") from None
    if skipped > max_bad_lines:
        raise CarmenError(f"{path}:{first_bad[0]}: malformed FLASER line: {first_bad[1]} "
                          f"({skipped} malformed FLASER lines, more than max_bad_lines={max_bad_lines})")
    if not poses:
        if first_bad is not None:
            raise CarmenError(f"{path}:{first_bad[0]}: malformed FLASER line: {first_bad[1]} (no valid scan in the file)")
        raise CarmenError(f"{path}: no FLASER lines in {n_lines} lines — not a CARMEN laser log?")
    stamps = np.asarray(stamps, dtype=np.float64)
    return CarmenLog(path=path, poses=np.asarray(poses, dtype=np.float64),
                     ranges=np.asarray(ranges, dtype=np.float32), angles=beam_angles(n_beams, params),
                     timestamps=stamps, line_numbers=np.asarray(lines, dtype=np.int64),
                     no_return_range=float(no_return_range), params=params, skipped=skipped,
                     problems=problems, other_lines=other,
                     non_monotonic=int(np.count_nonzero(np.diff(stamps) < 0)))


def read_arrays(path, **kwargs):
    """``(poses (N, 3), ranges (N, K), angles (K,), timestamps (N,))`` of a CARMEN log; see :func:`read`."""
    log = read(path, **kwargs)
    return log.poses, log.ranges, log.angles, log.timestamps


def _is_float(text):
    try:
        float(text)
        return True
    except ValueError:
        return False
