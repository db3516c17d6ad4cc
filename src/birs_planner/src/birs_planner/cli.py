"""Command-line tools of birs_planner (no ROS master needed).

Each ``*_main`` is the body of one script in ``birs_planner/scripts``. Errors in the input
are one line on stderr and exit code 2; no tracebacks (set BIRS_DEBUG=1 to see them).
"""
import argparse
import json
import os
import sys
import textwrap

from birs_planner import bim
from birs_planner.bim.site_file import read_site_file, with_site_lifts
from birs_planner.model.building import OLD_DATABASE
from birs_planner.model.transitions import find_transitions, transitions_by_storey_pair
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


def format_summary(building, transitions=None):
    """``transitions``: the building's lifts, stairs and ramps (default: found in the model)."""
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
    lines += format_transitions(transitions if transitions is not None else find_transitions(building))
    if building.passage_params is None:
        lines.append(f"note: this database was {OLD_DATABASE}")
    return "\n".join(lines)


def format_transitions(transitions):
    """Lines: the lifts, stairs and ramps per storey pair (model.transitions), and why a robot
    cannot use one."""
    pairs = transitions_by_storey_pair(t for t in transitions if len(t.storeys) >= 2)
    lines = [f"storey transitions: {_plural(len(pairs), 'storey pair')} joined"
             + (" (a plan stays on one storey without one)" if not pairs else "")]
    for (a, b), found in pairs.items():
        lines.append(f"  {a} <-> {b}:")
        for t in found:
            use = "passable" if t.passable else ("never passable for a wheeled robot" if t.kind == "stair" else
                                                 f"too steep (slope {t.slope:.2f})" if t.kind == "ramp" else "not used")
            lines.append(f"    {t.kind} {t.name} at ({t.position[0]:.2f}, {t.position[1]:.2f}): {use}; from {t.source}")
    for t in transitions:
        if len(t.storeys) < 2:
            lines.append(f"  {t.kind} {t.name} at ({t.position[0]:.2f}, {t.position[1]:.2f}) serves "
                         f"{t.storeys[0] if t.storeys else 'no storey'} only: not a transition ({t.source})")
    return lines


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
    p.add_argument("--site", metavar="YAML", help="a site file: lifts and hoists the model lacks or gets wrong "
                                                  "(see birs_planner.bim.site_file)")
    _add_passage_options(p)
    args = p.parse_args(argv)
    if args.output:
        _fail_fast_if_blocked(args.output, "-o")
    building = bim.read(args.building, progress=None if args.quiet else _progress,
                        passage_params=_passage_params(args))
    if not args.quiet:
        for w in building.warnings:
            print(f"  warning: {w}", file=sys.stderr)
    transitions = find_transitions(building)
    if args.site:
        transitions = with_site_lifts(transitions, read_site_file(args.site, building))
    if args.output:
        bim.save(building, args.output)
    if args.json:
        out = dict(building.summary(), source=building.source, output=args.output or "",
                   active_storey=building.storey_name(), by_storey=storey_reports(building),
                   transitions=[{"id": t.id, "name": t.name, "kind": t.kind, "x": round(t.position[0], 3),
                                 "y": round(t.position[1], 3), "storeys": t.storeys, "passable": t.passable,
                                 "slope": t.slope, "source": t.source} for t in transitions])
        print(json.dumps(out, sort_keys=True))
    else:
        print(format_summary(building, transitions))
        if args.output:
            print(f"wrote {args.output}")
    return 0


def _add_cache_option(p):
    p.add_argument("--no-cache", action="store_true",
                   help="import the IFC afresh instead of loading it from the model cache ($ROS_HOME/birs/cache, "
                        "keyed by the file's content, shared with the ROS nodes)")


def _read(args, progress=None):
    return bim.read(args.building, progress=progress, cache_dir=None if args.no_cache else bim.default_cache_dir())


def format_route(route):
    storeys = " -> ".join(dict.fromkeys(route.storeys)) if len(route.storeys) > 1 else route.storey or "(none)"
    lines = [f"{route.steps[0].name} -> {route.steps[-1].name} on storey {storeys} "
             f"(scan ages at {route.now})"]
    for step in route.steps:
        if step.kind == "room":
            lines.append(f"  room  {step.name:<28} W_V {step.weight:g}")
        elif step.kind == "passage":
            lines.append(f"  pass  {step.name:<28} W_E {step.weight:g}")
        elif step.kind == "lift":
            lines.append(f"  {step.passage_kind:<4}  {step.name + ' to ' + step.storey:<28} W_E {step.weight:g}")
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
    p.add_argument("--site", metavar="YAML", help="a site file: lifts and hoists the model lacks (bim.site_file)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    _add_cache_option(p)
    args = p.parse_args(argv)
    building = _read(args)
    transitions = with_site_lifts(find_transitions(building), read_site_file(args.site, building)) if args.site else None
    route = Planner(building, transitions).plan(args.start, args.goal, now=args.now)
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


CAMPAIGN_EXAMPLE = """example (the sample building's scan dates are relative to 2026-12-01):
  rosrun birs_planner birs_campaign src/birs_planner/data/sample_floor.ifc --now 2026-12-01 --older-than 30
  rosrun birs_planner birs_campaign office.birs.xml --storey 'Level 1' --robots jackal1 jackal2 \\
      --starts 2,15 60,15 --json"""


def campaign_main(argv=None):
    from birs_planner.planning.campaign import CampaignError
    from birs_planner.planning.campaign_plan import DEFAULT_SPEED
    p = argparse.ArgumentParser(
        prog="birs_campaign", formatter_class=argparse.RawDescriptionHelpFormatter, epilog=CAMPAIGN_EXAMPLE,
        description=textwrap.fill(  # filled here: the raw formatter keeps the example's lines
            "Plan a scan campaign offline (no ROS master needed), as the campaign server would: the rooms of "
            "a storey whose last scan is older than --older-than days at --now (or whose measured coverage "
            "is below --coverage), in the order of least route weight, the viewpoints to stand at in each, "
            "their predicted laser coverage and the estimated distance and time. High-hazard rooms are "
            "skipped unless --confirm-hazard. ROOM is a room's Name, LongName or GlobalId.", 79))
    p.add_argument("building", help="IFC file or .birs.xml database")
    p.add_argument("--storey", default="", help="storey name (default: the one with the most rooms)")
    p.add_argument("--rooms", nargs="+", default=[], metavar="ROOM", help="only these rooms (default: every room)")
    p.add_argument("--older-than", type=float, default=0.0, metavar="DAYS",
                   help="rooms last scanned more than DAYS ago (default 0: any scan age)")
    p.add_argument("--now", help="the clock's date (YYYY-MM-DD or ISO date-time) for scan ages; default: wall clock")
    p.add_argument("--coverage", type=float, default=0.8, metavar="FRACTION",
                   help="target laser coverage of each room, in (0, 1] (default 0.8)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--start", nargs=2, type=float, metavar=("X", "Y"),
                       help="where the robot is, in the map frame (default: the centre of the storey's first room "
                            "with an exterior door, else of its first room)")
    where.add_argument("--start-room", metavar="ROOM", help="the robot starts at this room's centre")
    p.add_argument("--robots", nargs="+", default=[], metavar="NAME",
                   help="a fleet: the rooms are split among these robots (needs --starts)")
    p.add_argument("--starts", nargs="+", default=[], metavar="X,Y", help="with --robots: where each robot is")
    p.add_argument("--confirm-hazard", action="store_true", help="scan high-hazard rooms too")
    p.add_argument("--return-to-start", action="store_true", help="the tour ends back in the start room")
    p.add_argument("--speed", type=float, default=DEFAULT_SPEED, metavar="M/S",
                   help=f"speed for the time estimates (default {DEFAULT_SPEED} m/s)")
    p.add_argument("--json", action="store_true", help="print the plan as one JSON object (progress on stderr)")
    _add_cache_option(p)
    args = p.parse_args(argv)
    if args.robots and (args.start or args.start_room):
        p.error("--robots takes --starts (one X,Y per robot), not --start or --start-room")
    if args.starts and not args.robots:
        p.error("--starts needs --robots (one name per position); the lone robot takes --start X Y")
    # before the (long) read: the options' names in the message, not the library's
    if not 0.0 < args.coverage <= 1.0:
        raise CampaignError(f"--coverage must be in (0, 1], got {args.coverage:g}")
    if not args.older_than >= 0:
        raise CampaignError(f"--older-than must be >= 0 days, got {args.older_than:g}")
    if not args.speed > 0:
        raise CampaignError(f"--speed must be > 0 m/s, got {args.speed:g}")
    from birs_planner.planning.hypergraph import resolve_now
    now = resolve_now(bim.parse_time(args.now, "--now") if args.now else None)
    robots = _fleet(args.robots, args.starts)

    building = _read(args, progress=_progress)
    storey = building.storey_name(args.storey)
    if robots:
        starts, start_note = robots, ""
    else:
        x, y, start_note = _lone_start(building, storey, args.start, args.start_room)
        starts = {"": (x, y)}
    if args.json:
        _progress(f"start: {_starts_text(starts, start_note)}")
    from birs_planner.grid.rasterize import rasterize
    from birs_planner.planning.campaign_plan import plan_campaign
    _progress(f"rasterising storey {storey or '(none)'}")
    grid = rasterize(building, storey=storey, cache_dir=None if args.no_cache else bim.default_cache_dir())
    _progress("planning the campaign (viewpoints per room)")
    plan = plan_campaign(building, grid, starts, now, storey, args.rooms, args.older_than, args.coverage,
                         args.confirm_hazard, args.return_to_start, speed=args.speed)
    if args.json:
        out = dict(plan.to_json(building), now=bim.format_time(now),
                   tour_weight=round(sum(plan.tour_weight.values()), 3),
                   starts={name: [round(v, 3) for v in xy] for name, xy in starts.items()})
        print(json.dumps(out))
    else:
        print(format_campaign(plan, building, now, args.older_than, _starts_text(starts, start_note)))
    return 0


def _fleet(names, positions):
    """{robot: (x, y)} of --robots and --starts ({} for the lone robot)."""
    from birs_planner.planning import fleet
    robots = [fleet.check_robot_name(n, "--robots") for n in names]
    if len(set(robots)) != len(robots):
        raise ValueError(f"--robots: a robot is listed twice: {' '.join(robots)}")
    if robots and len(positions) != len(robots):
        raise ValueError(f"--starts must give one X,Y per robot ({len(robots)}), got {len(positions)}")
    starts = {}
    for name, text in zip(robots, positions):
        try:
            x, y = (float(v) for v in text.split(","))
        except ValueError:
            raise ValueError(f"--starts: expected X,Y (two numbers, e.g. 2.5,15), got {text!r}") from None
        starts[name] = (x, y)
    return starts


def _lone_start(building, storey, point, room_key):
    """(x, y, what it is) where the lone robot starts: --start, --start-room's centre, or the
    centre of the storey's first room with an exterior door (where a robot comes in), else of its
    first room."""
    if point:
        return point[0], point[1], ""
    if room_key:
        room = building.room(room_key)
        if room.storey != storey:
            raise ValueError(f"--start-room: room {room.label} is on storey {room.storey or '(none)'}, "
                             f"not {storey or '(none)'}")
        return room.center[0], room.center[1], f"the centre of {room.label}"
    rooms = [r for r in building.rooms_on(storey) if r.id != bim.OUTSIDE]
    if not rooms:
        raise ValueError(f"storey {storey or '(none)'} has no rooms")
    entrances = {i for d in building.doors if bim.OUTSIDE in d.rooms for i in d.rooms}
    room = next((r for r in rooms if r.id in entrances), None)
    why = "the first room with an exterior door"
    if room is None:
        room, why = rooms[0], "the first room: none has an exterior door"
    return room.center[0], room.center[1], f"the centre of {room.label} ({why}; --start or --start-room to change)"


def _starts_text(starts, note=""):
    text = ", ".join(f"{name + ' ' if name else ''}({x:.2f}, {y:.2f})" for name, (x, y) in starts.items())
    return f"{text}, {note}" if note else text


def _duration(seconds):
    return f"{seconds:.0f} s" if seconds < 90 else f"{seconds / 60:.1f} min"


def format_campaign(plan, building, now, older_than_days, start=""):
    """The plan as people read it: rooms in visiting order, skipped rooms, totals."""
    label = {r.id: r.label for r in building.rooms}
    fleet = plan.robots != [""]
    age = f"last scanned over {older_than_days:g} days ago" if older_than_days else "scanned at any age"
    lines = [f"scan campaign on storey {plan.storey or '(none)'}, clock {bim.format_time(now)}",
             f"  rooms {age} or never, or seen below the coverage target {plan.coverage_target:.0%}"]
    if start:
        lines.append(f"  start: {start}")
    lines.append(f"{_plural(len(plan.rooms), 'room')} to scan, in visiting order:" if plan.rooms else "no room to scan")
    for k, r in enumerate(plan.rooms, 1):
        who = f" [{r.robot}]" if fleet else ""
        spots = ", ".join(f"({x:.2f}, {y:.2f})" for x, y in r.viewpoints) or "none"
        lines.append(f"  {k}. {r.label}{who}: {r.why}")
        lines.append(f"     viewpoints: {spots}")
        note = f" ({r.plan_note})" if r.plan_note else ""
        lines.append(f"     predicted coverage {r.predicted:.0%}{note}; "
                     f"about {r.distance_m:.1f} m, {_duration(r.time_s)}")
    if plan.skipped:
        lines.append(f"skipped: {len(plan.skipped)}")
        lines += [f"  {label.get(i, i)} ({outcome}): {why}" for i, outcome, why in plan.skipped]
    lines.append(f"not selected: {_plural(len(plan.not_selected), 'room')} (scanned recently enough)")
    weight = sum(plan.tour_weight.values())
    if not fleet:
        lines.append(f"total: about {plan.distance_m:.1f} m, {_duration(plan.time_s())}, route weight {weight:g}")
        return "\n".join(lines)
    lines.append(f"total: about {plan.distance_m:.1f} m, {_duration(plan.time_s())} (the longest robot's tour), "
                 f"route weight {weight:g}")
    for name in plan.robots:
        tour = plan.tour(name)
        lines.append(f"  robot {name}: {_plural(len(tour), 'room')}, about {sum(r.distance_m for r in tour):.1f} m, "
                     f"{_duration(plan.time_s(name))}, route weight {plan.tour_weight.get(name, 0.0):g}")
    return "\n".join(lines)
