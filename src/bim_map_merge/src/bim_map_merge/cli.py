"""Command-line tools of bim_map_merge (no ROS master needed).

``carmen_to_map_main`` is the body of ``scripts/carmen_to_map``. Input errors are one line on
stderr and exit code 2 (``birs_planner.cli.run``).
"""
import argparse
import math
import os
import sys
import time

import numpy as np

from birs_planner.grid import gridmap

from . import carmen, mapping
from .log_odds import LogOddsParams


def _positive(text):
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (v > 0 and math.isfinite(v)):
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return v


def _probability(text):
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a probability, got {text!r}") from None
    if not 0.0 < v < 1.0:
        raise argparse.ArgumentTypeError(f"expected a probability in (0, 1), got {text!r}")
    return v


def render_png(grid, path):
    """The map as map_saver draws it (black occupied, white free, grey unknown), top row = max y."""
    from PIL import Image
    occ = grid.occupancy[::-1]
    pixels = np.full(occ.shape, 205, dtype=np.uint8)
    pixels[(occ >= 0) & (occ < 50)] = 254
    pixels[occ >= 50] = 0
    Image.fromarray(pixels, mode="L").save(path)
    return path


def carmen_to_map_main(argv=None):
    p = argparse.ArgumentParser(
        prog="carmen_to_map",
        description="Build a ROS map_server map (map.pgm + map.yaml) from a CARMEN laser log with known "
                    "(corrected) poses, using the bim_map_merge log-odds core from an unknown prior.")
    p.add_argument("log", help="CARMEN log, plain or gzipped (FLASER lines are used)")
    p.add_argument("-o", "--output", required=True, help="output directory (created if missing)")
    p.add_argument("--resolution", type=_positive, default=0.05, help="metres per cell (default 0.05)")
    p.add_argument("--png", action="store_true", help="also write BASENAME.png, the map as a picture")
    p.add_argument("--basename", default="map", help="file names BASENAME.pgm/.yaml/.png (default map)")
    p.add_argument("--max-range", type=_positive, default=mapping.DEFAULT_MAX_RANGE,
                   help="returns at or beyond this (m) only clear free space up to it (default "
                        "%(default)s); the log's ~81.9 m value is the no-return code (see --no-return)")
    p.add_argument("--max-clear-range", type=_positive, default=None,
                   help="how far a no-return beam clears (m, default: --max-range)")
    p.add_argument("--no-return", choices=("ignore", "clear"), default="ignore",
                   help="beams with the no-return value (>= 80 m): ignore them (default; in SICK logs the "
                        "code also means dazzle/error, and clearing with them erodes walls) or clear "
                        "free space along them up to --max-clear-range")
    p.add_argument("--occupied-thresh", type=_probability, default=mapping.MAPPING_LOG_ODDS.occupied_threshold,
                   help="occupancy probability from which a cell is written occupied (default 0.6: "
                        "net evidence of at least one hit)")
    p.add_argument("--free-thresh", type=_probability, default=mapping.MAPPING_LOG_ODDS.free_threshold,
                   help="occupancy probability up to which a cell is written free (default 0.45: net "
                        "evidence of at least one miss); in between is unknown")
    p.add_argument("--margin", type=float, default=1.0, help="metres added around the map (default 1)")
    p.add_argument("--passes", type=int, default=1, help="replay the log this many times (default 1)")
    p.add_argument("--max-bad-lines", type=int, default=10,
                   help="malformed FLASER lines skipped before giving up (default 10)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress messages")
    args = p.parse_args(argv)
    if args.free_thresh >= args.occupied_thresh:
        raise ValueError(f"--free-thresh {args.free_thresh} must be below --occupied-thresh {args.occupied_thresh}")
    if args.passes < 1:
        raise ValueError(f"--passes must be >= 1, got {args.passes}")
    if not os.path.basename(args.basename) == args.basename or not args.basename:
        raise ValueError(f"--basename must be a plain file name, got {args.basename!r}")

    def progress(msg):
        if not args.quiet:
            print(f"  .. {msg}", file=sys.stderr, flush=True)

    t0 = time.perf_counter()
    log = carmen.read(args.log, max_bad_lines=args.max_bad_lines)
    progress(log.summary())
    for lineno, reason in log.problems[:5]:
        print(f"  warning: {args.log}:{lineno}: skipped malformed FLASER line: {reason}", file=sys.stderr)
    params = LogOddsParams(occupied_threshold=args.occupied_thresh, free_threshold=args.free_thresh)
    merged = mapping.map_from_log(log, args.resolution, args.max_range, args.max_clear_range, args.margin,
                                  params, passes=args.passes, progress=progress,
                                  no_return_clears=args.no_return == "clear")
    grid = merged.to_gridmap()
    yaml_path = gridmap.save_map(grid, args.output, basename=args.basename, with_classes=False)
    written = [yaml_path]
    if args.png:
        written.append(render_png(grid, os.path.join(args.output, args.basename + ".png")))
    dt = time.perf_counter() - t0
    occ = grid.occupancy
    print(f"{yaml_path}: {grid.width} x {grid.height} cells at {args.resolution} m, origin "
          f"({grid.origin[0]:.2f}, {grid.origin[1]:.2f}); {int((occ == 100).sum())} occupied, "
          f"{int((occ == 0).sum())} free; {len(log)} scans x {args.passes} in {dt:.1f} s")
    if args.png:
        print(f"wrote {written[-1]}")
    return 0
