"""Command-line tools of birs_planner (no ROS master needed).

Each ``*_main`` is the body of one script in ``birs_planner/scripts``. Errors in the input
are one line on stderr and exit code 2; no tracebacks (set BIRS_DEBUG=1 to see them).
"""
import argparse
import json
import os
import sys

from birs_planner import bim
from birs_planner.model.building import OLD_DATABASE
from birs_planner.grid.gridmap import MapFileError
from birs_planner.planning.planner import PlanningError

EXIT_INPUT_ERROR = 2


def run(main, argv=None):
    """Run ``main(argv)`` turning expected failures into one-line errors."""
    prog = os.path.basename(sys.argv[0])
    try:
        return main(argv) or 0
    except (bim.BuildingError, MapFileError, PlanningError, ValueError, KeyError, OSError) as exc:
        if os.environ.get("BIRS_DEBUG"):
            raise
        text = exc.args[0] if isinstance(exc, KeyError) and exc.args else str(exc)
        print(f"{prog}: error: {text}", file=sys.stderr)
        return EXIT_INPUT_ERROR
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130


def _fail_fast_if_blocked(path, what, directory=False):
    """Before the (long) work: a regular file where the output's directory must be is an error."""
    from birs_planner.common.atomic_file import refuse_file_in_the_way
    refuse_file_in_the_way(path if directory else os.path.dirname(os.path.abspath(path)), what, path)


def _progress(msg):
    print(f"  .. {msg}", file=sys.stderr, flush=True)


def format_summary(building):
    s = building.summary()
    never = sum(1 for r in building.rooms if r.last_scan is None)
    high = sum(1 for r in building.rooms if r.hazard_level == "high")
    outside = sum(1 for d in building.doors if bim.OUTSIDE in d.rooms)
    materials = ", ".join(f"{k} {v}" for k, v in s["walls_by_material"].items()) or "none"
    lines = [
        f"{os.path.basename(building.source)} ({s['schema']}): {s['name']}",
        f"  storeys:       {len(s['storeys'])} ({', '.join(s['storeys']) or '-'})",
        f"  rooms:         {s['rooms']} (high hazard: {high}, never scanned: {never})",
        f"  doors:         {s['doors']} ({s['doors_joining_rooms']} join rooms, {outside} to outside)",
        f"  passages:      {_kinds(s['passages'], with_doors=False)} (door-less)",
        f"  walls:         {s['walls']} by material: {materials}",
        f"  curtain walls: {s['curtain_walls']} (rooms bounded by one: {s['rooms_with_curtain_wall']})",
        f"  equipment:     {s['equipment']}, map changes: {s['changes']}",
    ]
    active, why = building.default_storey()
    for report in storey_reports(building):
        mark = f" (active by default: {why})" if active is not None and report["storey"] == active.name else ""
        lines.append(f"storey {report['storey'] or '(none)'}{mark}: {_plural(report['rooms'], 'room')}; "
                     f"passages: {_kinds(report['passages'])}")
        islands = report["islands"]
        lines.append(f"  {_plural(len(islands), 'island')} (rooms joined indoors by doors and passages)")
        for k, island in enumerate(islands, 1):
            names = island["rooms"]
            shown = names if (k > 1 or len(names) <= ISLAND_NAMES_SHOWN) else \
                names[:ISLAND_NAMES_SHOWN] + [f"... {len(names) - ISLAND_NAMES_SHOWN} more"]
            exits = _plural(island["exterior_doors"], "exterior door")
            if k == 1:
                how = f" ({exits})" if island["exterior_doors"] else " (no exterior door)"
            elif island["exterior_doors"]:
                how = f", reached only from outside ({exits})"
            else:
                how = ", closed off: no door or passage reaches it"
            lines.append(f"    {k}. {_plural(len(names), 'room')}{how}: {', '.join(shown)}")
    if building.passage_params is None:
        lines.append(f"note: this database was {OLD_DATABASE}")
    return "\n".join(lines)


#: The largest island lists this many room names (the small ones, the interesting ones, all).
ISLAND_NAMES_SHOWN = 12


def _plural(n, word):
    if n == 1:
        return f"1 {word}"
    return f"{n} {word[:-1] + 'ies' if word.endswith('ry') else word + 's'}"


def _kinds(counts, with_doors=True):
    from birs_planner.bim.passages import KIND_LABELS
    return ", ".join(_plural(n, KIND_LABELS[k]) for k, n in counts.items() if with_doors or k != "door")


def storey_reports(building):
    """Per storey with rooms: rooms, passages by kind, islands (names, exterior doors)."""
    reports = []
    names = [s.name for s in building.storeys] or [""]
    for name in names:
        rooms = building.rooms_on(name)
        if not rooms:
            continue
        islands = []
        for island in building.islands(name):
            ids = {r.id for r in island}
            exits = sum(1 for d in building.doors if bim.OUTSIDE in d.rooms and ids & set(d.rooms))
            islands.append({"rooms": [f"{r.name} {r.long_name}".strip() if r.long_name and r.long_name != r.name
                                      else r.name for r in island],
                            "room_ids": [r.id for r in island], "exterior_doors": exits})
        reports.append({"storey": name, "rooms": len(rooms), "passages": building.passages_by_kind(name),
                        "islands": islands})
    return reports


def _add_passage_options(p):
    from birs_planner.bim.passages import PassageParams
    d = PassageParams()
    p.add_argument("--passage-min-width", type=float, default=d.min_width, metavar="M",
                   help=f"narrowest door-less passage: the robot's width plus clearance (default {d.min_width} m)")
    p.add_argument("--passage-max-gap", type=float, default=d.max_gap, metavar="M",
                   help=f"footprints at most this far apart may share an open boundary (default {d.max_gap} m)")


def _passage_params(args):
    from birs_planner.bim.passages import PassageParams
    return PassageParams(min_width=args.passage_min_width, max_gap=args.passage_max_gap)


def import_main(argv=None):
    p = argparse.ArgumentParser(
        prog="birs_import",
        description="Read a building (IFC2X3/IFC4 file, or a BIRS XML database), print a summary "
                    "with, per storey, the rooms, the passages joining them by kind and the islands "
                    "(groups of rooms joined indoors), and optionally write it as a BIRS XML database.")
    p.add_argument("building", help="IFC file or .birs.xml database")
    p.add_argument("-o", "--output", help="write the BIRS XML database here (atomically)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress messages")
    _add_passage_options(p)
    args = p.parse_args(argv)
    if args.output:
        _fail_fast_if_blocked(args.output, "-o")
    building = bim.read(args.building, progress=None if args.quiet else _progress,
                        passage_params=_passage_params(args))
    if not args.quiet:
        for w in building.warnings:
            print(f"  warning: {w}", file=sys.stderr)
    if args.output:
        bim.save(building, args.output)
    if args.json:
        out = dict(building.summary(), source=building.source, output=args.output or "",
                   active_storey=building.storey_name(), by_storey=storey_reports(building))
        print(json.dumps(out, sort_keys=True))
    else:
        print(format_summary(building))
        if args.output:
            print(f"wrote {args.output}")
    return 0


def _add_cache_option(p):
    p.add_argument("--no-cache", action="store_true",
                   help="import the IFC afresh instead of loading it from the model cache ($ROS_HOME/birs/cache, "
                        "keyed by the file's content, shared with the ROS nodes)")


def _read(args):
    return bim.read(args.building, cache_dir=None if args.no_cache else bim.default_cache_dir())


def format_route(route):
    lines = [f"{route.steps[0].name} -> {route.steps[-1].name} on storey {route.storey or '(none)'} "
             f"(scan ages at {route.now})"]
    for step in route.steps:
        if step.kind == "room":
            lines.append(f"  room  {step.name:<28} W_V {step.weight:g}")
        elif step.kind == "passage":
            lines.append(f"  pass  {step.name:<28} W_E {step.weight:g}")
        else:
            how = "pushed" if step.pushed else "pulled"
            lines.append(f"  door  {step.name + ' (' + how + ')':<28} W_E {step.weight:g}")
    lines.append(f"total weight {route.total_weight:g}")
    if route.avoided_hazards:
        lines.append(f"avoided hazards: {', '.join(route.avoided_hazards)}")
    lines.append(route.message)
    return "\n".join(lines)


def plan_main(argv=None):
    from birs_planner.planning.planner import Planner
    p = argparse.ArgumentParser(
        prog="birs_plan",
        description="Plan the lowest-weight room/door route between two rooms of a building "
                    "(no ROS master needed). ROOM is a room's Name, LongName or GlobalId.")
    p.add_argument("--building", required=True, help="IFC file or .birs.xml database")
    p.add_argument("--from", dest="start", required=True, metavar="ROOM", help="start room")
    p.add_argument("--to", dest="goal", required=True, metavar="ROOM", help="goal room")
    p.add_argument("--now", help="date (YYYY-MM-DD or ISO date-time) for scan ages; default: wall clock")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    _add_cache_option(p)
    args = p.parse_args(argv)
    building = _read(args)
    route = Planner(building).plan(args.start, args.goal, now=args.now)
    print(json.dumps(route.to_json()) if args.json else format_route(route))
    return 0


def rasterize_main(argv=None):
    from birs_planner.grid import rasterize as bim_grid
    from birs_planner.grid.gridmap import save_map
    p = argparse.ArgumentParser(
        prog="birs_rasterize",
        description="Rasterise a building into a ROS map_server map (map.pgm + map.yaml), a "
                    "material-class grid (classes.png + classes.yaml) and a coloured preview.png.")
    p.add_argument("building", help="IFC file or .birs.xml database")
    p.add_argument("--resolution", type=float, default=0.05, help="metres per cell (default 0.05)")
    p.add_argument("--lidar-height", type=float, default=0.3, help="slice height above the floor, m (default 0.3)")
    p.add_argument("--storey", default="", help="storey name (default: the one with the most rooms)")
    p.add_argument("--margin", type=float, default=1.0, help="border around the building, m (default 1.0)")
    p.add_argument("--closed-doors", default="", help="comma-separated door names/ids drawn closed, or '*'")
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="output directory")
    _add_cache_option(p)
    args = p.parse_args(argv)
    _fail_fast_if_blocked(args.output, "-o", directory=True)
    building = _read(args)
    storey = building.storey_name(args.storey)
    closed = [d for d in args.closed_doors.split(",") if d.strip()]
    grid = bim_grid.rasterize(building, resolution=args.resolution, lidar_height=args.lidar_height,
                              storey=storey, margin=args.margin, closed_doors=closed)
    yaml_path = save_map(grid, args.output)
    preview = bim_grid.save_preview(grid, building, os.path.join(args.output, "preview.png"), storey=storey)
    occupied = int((grid.occupancy >= 50).sum())
    glass = int(((grid.classes == grid.class_id("glass")) & (grid.occupancy >= 50)).sum())
    print(f"storey {storey or '(none)'}: {grid.width} x {grid.height} cells at {grid.resolution} m, "
          f"origin {grid.origin}: "
          f"{occupied} occupied ({glass} glass)")
    print(f"wrote {yaml_path}, {os.path.join(args.output, 'classes.yaml')}, {preview}")
    return 0


def export_main(argv=None):
    from birs_planner.reporting import bcf_export
    from birs_planner.reporting import export
    p = argparse.ArgumentParser(
        prog="birs_export",
        description="Export what the robot found (map changes, located equipment, scan dates, missions) from a "
                    "BIRS database for the BIM team: a BCF file with one topic per finding (viewpoint and snapshot "
                    "included) and an as-found IFC (a copy of the source IFC with the findings in it), which BIM "
                    "tools (Solibri, BIMcollab, Revit, Bonsai, Navisworks) open, and a mission report (rooms "
                    "visited, laser coverage per room, distance, time, localization quality, findings) as "
                    "report.html and report.json. Exporting again gives the same topic GUIDs, so a tool updates "
                    "its topics instead of duplicating them. Nothing is written unless every output can be.")
    p.add_argument("database", help="BIRS XML database (e.g. $ROS_HOME/birs.birs.xml after a mission)")
    p.add_argument("--bcf", metavar="OUT.bcfzip", help="write the BCF file here")
    p.add_argument("--bcf-version", choices=bcf_export.BCF_VERSIONS, default="2.1", help="BCF-XML version (default 2.1)")
    p.add_argument("--author", default=bcf_export.DEFAULT_AUTHOR,
                   help=f"CreationAuthor of the topics, an e-mail address (default {bcf_export.DEFAULT_AUTHOR})")
    p.add_argument("--as-found", metavar="OUT.ifc", help="write the as-found IFC here")
    p.add_argument("--ifc", metavar="SOURCE.ifc",
                   help="the source IFC the as-found IFC copies (default: the one the database was made from)")
    p.add_argument("--report", metavar="OUT_DIR", help="write the mission report (report.html, report.json) here")
    args = p.parse_args(argv)
    if not (args.bcf or args.as_found or args.report):
        p.error("nothing to export: give --bcf OUT.bcfzip, --as-found OUT.ifc and/or --report OUT_DIR")
    for what, path in (("--bcf", args.bcf), ("--as-found", args.as_found)):
        if path:
            export.writable_output(path, what)  # before the database is read: a typo fails fast
    if args.report:
        export.writable_directory(args.report, "--report")
    building = bim.read(args.database)
    for line in export.export(building, args.bcf, args.as_found, args.ifc, args.bcf_version, args.author,
                              report_dir=args.report):
        print(line)
    return 0
