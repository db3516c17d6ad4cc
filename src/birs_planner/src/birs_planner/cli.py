"""Command-line tools of birs_planner (no ROS master needed).

Each ``*_main`` is the body of one script in ``birs_planner/scripts``. Errors in the input
are one line on stderr and exit code 2; no tracebacks (set BIRS_DEBUG=1 to see them).
"""
import argparse
import json
import os
import sys

from . import bim

EXIT_INPUT_ERROR = 2


def run(main, argv=None):
    """Run ``main(argv)`` turning expected failures into one-line errors."""
    prog = os.path.basename(sys.argv[0])
    try:
        return main(argv) or 0
    except (bim.BuildingError, ValueError, KeyError, OSError) as exc:
        if os.environ.get("BIRS_DEBUG"):
            raise
        text = exc.args[0] if isinstance(exc, KeyError) and exc.args else str(exc)
        print(f"{prog}: error: {text}", file=sys.stderr)
        return EXIT_INPUT_ERROR
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130


def _progress(msg):
    print(f"  .. {msg}", file=sys.stderr, flush=True)


def format_summary(building):
    s = building.summary()
    never = sum(1 for r in building.rooms if r.last_scan is None)
    high = sum(1 for r in building.rooms if r.hazard_level == "high")
    outside = sum(1 for d in building.doors if bim.OUTSIDE in d.rooms)
    materials = ", ".join(f"{k} {v}" for k, v in s["walls_by_material"].items()) or "none"
    return "\n".join([
        f"{os.path.basename(building.source)} ({s['schema']}): {s['name']}",
        f"  storeys:       {len(s['storeys'])} ({', '.join(s['storeys']) or '-'})",
        f"  rooms:         {s['rooms']} (high hazard: {high}, never scanned: {never})",
        f"  doors:         {s['doors']} ({s['doors_joining_rooms']} join rooms, {outside} to outside)",
        f"  walls:         {s['walls']} by material: {materials}",
        f"  curtain walls: {s['curtain_walls']} (rooms bounded by one: {s['rooms_with_curtain_wall']})",
        f"  equipment:     {s['equipment']}, map changes: {s['changes']}",
    ])


def import_main(argv=None):
    p = argparse.ArgumentParser(
        prog="birs_import",
        description="Read a building (IFC2X3/IFC4 file, or a BIRS XML database), print a summary "
                    "and optionally write it as a BIRS XML database.")
    p.add_argument("building", help="IFC file or .birs.xml database")
    p.add_argument("-o", "--output", help="write the BIRS XML database here (atomically)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress messages")
    args = p.parse_args(argv)
    building = bim.read(args.building, progress=None if args.quiet else _progress)
    if not args.quiet:
        for w in building.warnings:
            print(f"  warning: {w}", file=sys.stderr)
    if args.output:
        bim.save(building, args.output)
    if args.json:
        out = dict(building.summary(), source=building.source, output=args.output or "")
        print(json.dumps(out, sort_keys=True))
    else:
        print(format_summary(building))
        if args.output:
            print(f"wrote {args.output}")
    return 0
