#!/usr/bin/env python3
"""make demo: the paper's experiment on the bundled building, headless, end to end.

Phases (one progress line each):
  1. start the full stack (launch/birs.launch, simulator on sim time) and off-screen rviz;
  2. plan west -> east: the high hazard in CORRIDOR SUD 1 forces the north corridor, and the
     supervisor is told which hazard was avoided;
  3. drive there, localized by semantic AMCL (not ground truth), merging scans into the map;
  4. report the unmapped obstacle the merger found (a pallet in the north corridor);
  5. survey the goal room and register the two UWB-tagged items;
  6. plan and drive back east -> west, through rooms not just visited;
  6b. a scan campaign (birs_msgs/ScanCampaign): every room last scanned more than 30 days before
     the scenario's date or seen less than 80 % (the coverage stored from the drives so far), each
     from planned viewpoints until the merger measures 80 % of its floor;
  6c. to PLATEAU NORD on Niveau 1 through the lift ASCENSEUR A1 (issue 37): the stack switches
     storey on the way (map, AMCL, merger, locator, simulator) and rviz shows Niveau 1;
  7. reload the database, write out/demo/report.md + report.json + plot.png (+ rviz screenshots:
     the overview and a view following the robot, side by side), the findings for the BIM team
     (findings.bcfzip, as_found.ifc: birs_planner.reporting.export) and the mission report
     (mission_report.html + mission_report.json: birs_planner.reporting.report, with the screenshots).
Exit code 0 only when every phase succeeded.
"""
import argparse
import atexit
import json
import math
import os
import sys
import threading
import time

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
SAMPLE = os.path.join(ROOT, "src/birs_planner/data/sample_floor.ifc")
UPPER_ROOM = "PLATEAU NORD"  # on Niveau 1, above the east wing
from scenario import NOW, SCENARIO_DIR, launch_stack, stop_stack, wait_for_launch  # noqa: E402  (tools/ is not a package)


def progress(phase, text):
    print(f"[demo {phase}/7] {text}", flush=True)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default=os.path.join(ROOT, "out", "demo"))
    p.add_argument("--building", default=SAMPLE)
    p.add_argument("--localization", default="amcl", choices=("amcl", "truth"))
    p.add_argument("--no-rviz", action="store_true", help="skip the rviz screenshots")
    p.add_argument("--timeout", type=float, default=600.0, help="seconds allowed per drive")
    args = p.parse_args()
    os.makedirs(args.out, exist_ok=True)
    database = os.path.join(args.out, "building.birs.xml")
    log = open(os.path.join(args.out, "roslaunch.log"), "w")
    launch = launch_stack(
        [f"building:={args.building}", f"database:={database}", "reset_database:=true", f"now:={NOW}",
         f"localization:={args.localization}", f"obstacles:={os.path.join(SCENARIO_DIR, 'obstacles.yaml')}",
         f"anchors:={os.path.join(SCENARIO_DIR, 'anchors.yaml')}", "survey_lane_spacing:=4.0"], log)
    try:
        return run(args, database, launch)
    finally:
        stop_stack(launch)


def run(args, database, launch):
    import rospy
    from actionlib_msgs.msg import GoalStatus

    from birs_planner import bim
    from scenario import GOAL_ROOM, START_ROOM, StackClient, check_database, scenario_truth

    t_start = time.time()
    progress(1, "starting the stack (map server, planner, follower, semantic AMCL, merger, UWB locator, simulator)")
    wait_for_launch(launch, "demo", f"{args.out}/roslaunch.log")
    rospy.init_node("birs_demo", disable_signals=True)
    stack = StackClient()
    try:
        stack.wait_ready(120)
    except (rospy.ROSException, RuntimeError) as exc:
        raise SystemExit(f"demo: the stack did not come up: {exc}; see {args.out}/roslaunch.log")
    startup = time.time() - t_start
    progress(1, f"stack ready in {startup:.1f} s")

    viewer = None
    shots = {}
    if not args.no_rviz:
        from birs_planner.reporting.screenshot import OffscreenRviz, ScreenshotError
        try:
            # the 64 m building across the 1400 px overview (no side panels in screenshots)
            viewer = OffscreenRviz(os.path.join(ROOT, "rviz", "birs.rviz"), log_dir=args.out, follow_width=700,
                                   overview_scale=20.5)
            atexit.register(viewer.close)
            viewer.wait_until_rendering()
        except ScreenshotError as exc:
            raise SystemExit(f"demo: rviz cannot render off-screen: {exc}")

    def shot(name):
        if viewer is not None:
            time.sleep(2.0)  # let rviz draw the latest messages
            shots[name] = viewer.capture(os.path.join(args.out, f"rviz_{name}.png"))

    report = {"startup_s": round(startup, 1), "now": NOW, "routes": [], "localization": {}, "changes": [],
              "equipment": [], "screenshots": shots}
    samples = []

    def drive(phase, start, goal, keep_samples=True):
        route = stack.plan(start, goal)
        if not route.success:
            raise SystemExit(f"demo: planning {start} -> {goal} failed: {route.message}")
        rooms = [s.name for s in route.semantic_path if s.kind == s.ROOM]
        progress(phase, f"route {start} -> {goal}: {' -> '.join(rooms)} (weight {route.total_weight:g})")
        progress(phase, f"planner says: {route.message}")
        entry = {"from": start, "to": goal, "rooms": rooms, "total_weight": route.total_weight,
                 "warning": route.warning, "avoided_hazards": list(route.avoided_hazards), "message": route.message}
        half = {"done": False}

        def feedback(fb):
            if phase == 3 and not half["done"] and fb.waypoint_index >= max(1, fb.waypoint_count // 2):
                half["done"] = True
                threading.Thread(target=shot, args=("mid_route",), daemon=True).start()
        if phase == 3:
            shot("start")  # the planned route is on screen now
        t0 = time.time()
        try:
            state, result, drive_samples = stack.drive(goal, args.timeout, feedback)
        except RuntimeError as exc:
            raise SystemExit(f"demo: {exc}")
        if state != GoalStatus.SUCCEEDED:
            raise SystemExit(f"demo: driving to {goal} failed: {result.message if result else 'no result'}")
        entry.update(distance_m=round(result.distance_m, 2), duration_s=round(result.duration_s, 1),
                     wall_time_s=round(time.time() - t0, 1), rooms_crossed=list(result.rooms_crossed),
                     samples=(len(samples), len(samples) + len(drive_samples)),
                     localization=stack.localization_stats(drive_samples))
        if keep_samples:  # the plot and the localization figures are of Niveau 0
            samples.extend(drive_samples)
        progress(phase, f"arrived in {goal}: {result.distance_m:.1f} m in {result.duration_s:.0f} s (sim time), "
                        f"AMCL mean error {entry['localization'].get('mean_error_m')} m")
        report["routes"].append(entry)
        return entry

    obstacles, anchors = scenario_truth()
    initial = bim.read(database)
    progress(2, "planning west -> east with the hazard in CORRIDOR SUD 1")
    outbound = drive(3, START_ROOM, GOAL_ROOM)

    progress(4, "map changes found by merging the scans into the BIM map")
    for c in stack.changes(commit=True):
        kind = ("new_obstacle", "missing_element")[c.kind]
        nearest = min(obstacles, key=lambda o: math.hypot(o["x"] - c.center.x, o["y"] - c.center.y))
        err = math.hypot(nearest["x"] - c.center.x, nearest["y"] - c.center.y)
        report["changes"].append({"id": c.id, "kind": kind, "center": [round(c.center.x, 3), round(c.center.y, 3)],
                                  "size": [round(c.size.x, 2), round(c.size.y, 2)], "room_id": c.room_id,
                                  "nearest_true_obstacle": nearest["name"], "error_m": round(err, 3)})
        progress(4, f"{kind} at ({c.center.x:.2f}, {c.center.y:.2f}), {c.size.x:.2f} x {c.size.y:.2f} m "
                    f"({err:.2f} m from {nearest['name']})")
    if not report["changes"]:
        progress(4, "no change found")

    progress(5, f"surveying {GOAL_ROOM} for UWB-tagged equipment")
    survey = stack.survey(GOAL_ROOM)
    if not survey.success:
        raise SystemExit(f"demo: survey failed: {survey.message}")
    for item in survey.equipment:
        true = anchors.get(item.id)
        err = math.hypot(true["x"] - item.position.x, true["y"] - item.position.y) if true else float("nan")
        report["equipment"].append({"id": item.id, "name": item.name, "estimate": [round(item.position.x, 3),
                                    round(item.position.y, 3)], "truth": [true["x"], true["y"]] if true else None,
                                    "error_m": round(err, 3), "room_id": item.room_id})
        progress(5, f"{item.id} {item.name}: ({item.position.x:.2f}, {item.position.y:.2f}), error {err:.2f} m")
    shot("goal")

    progress(6, "planning and driving back east -> west")
    back = drive(6, GOAL_ROOM, START_ROOM)

    report["campaign"] = scan_campaign(stack)
    shot("campaign")  # the campaign's viewpoints, coloured by each room's outcome

    progress(6, f"to {UPPER_ROOM} on Niveau 1 through the lift")
    upper = drive(6, START_ROOM, UPPER_ROOM, keep_samples=False)
    report["upper_storey"] = upper
    shot("niveau_1")  # the stack on Niveau 1: its map, the robot at the goal

    progress(7, "checking the database and writing the report")
    building = bim.read(database)
    names = {r.id: r.label for r in building.rooms}
    for e in report["equipment"]:
        e["room"] = names.get(e["room_id"], "")
        expected = building.room_at(*e["truth"], building.storey_name()) if e["truth"] else None
        e["expected_room"] = expected.label if expected else ""
    for c in report["changes"]:
        c["room"] = names.get(c["room_id"], "")
    items, problems = check_database(database, initial, anchors, stack.span(),
                                     {e["id"]: e["estimate"] for e in report["equipment"]},
                                     crossed=upper["rooms_crossed"])
    report["database"] = {"equipment": items, "problems": problems}
    for text in problems:
        progress(7, f"database check: {text}")
    if not problems:
        progress(7, "database check: every item within 0.3 m in its room, every date in the scenario, "
                    "on Niveau 1 only the rooms driven through touched")
    report["changes_in_database"] = len(building.changes)
    report["localization"] = dict(stack.localization_stats(samples), source=args.localization)
    report["return_differs"] = outbound["rooms"][1:-1] != back["rooms"][1:-1][::-1]
    with open(os.path.join(args.out, "report.json"), "w") as f:
        json.dump(report, f, indent=2)
    write_plot(args.out, building, samples, report)
    write_markdown(args.out, report)
    progress(7, f"wrote {args.out}/report.md, report.json, plot.png")
    from birs_planner.reporting import export
    from birs_planner.reporting import report as mission_report
    building = wait_for_missions(database, 3)  # the merger records each mission just after its end
    for line in export.export(building, os.path.join(args.out, export.BCF_FILE),
                              os.path.join(args.out, export.AS_FOUND_FILE), SAMPLE):
        progress(7, line)
    pictures = []
    for name, path in shots.items():
        with open(path, "rb") as f:
            pictures.append((f"rviz at {name.replace('_', ' ')}: the building, and the robot 15 m across", f.read()))
    files = mission_report.report_files(building, pictures=pictures, cache_dir=bim.default_cache_dir())
    for name, data in files.items():
        with open(os.path.join(args.out, "mission_" + name), "wb") as f:
            f.write(data)
    progress(7, f"wrote {args.out}/mission_report.html and mission_report.json: {len(building.missions)} mission(s)")
    if problems:
        print(f"demo: the final database is wrong ({len(problems)} problem(s), see {args.out}/report.md)",
              file=sys.stderr)
        return 1
    return 0


def scan_campaign(stack):
    """Phase 6b: a campaign over every room scanned more than 30 days ago or seen too little; its result."""
    from actionlib_msgs.msg import GoalStatus
    from birs_msgs.msg import ScanCampaignGoal
    progress(6, "scan campaign: every room last scanned more than 30 days ago or seen less than 80 %")
    seen = set()

    def feedback(f):
        if (f.room_index, f.room) not in seen:
            seen.add((f.room_index, f.room))
            progress(6, f"campaign: room {f.room_index} of {f.room_count}: {f.room}, about {f.eta_s / 60:.1f} min left")
    state, result = stack.campaign(ScanCampaignGoal(older_than_days=30), 900, feedback)
    if state != GoalStatus.SUCCEEDED or result is None:
        raise SystemExit(f"demo: scan campaign failed: {result.message if result else 'no result'}")
    for r in result.campaign.rooms:
        progress(6, f"campaign: {r.room}: {r.outcome}, coverage {max(r.coverage_before, 0):.0%} -> "
                    f"{max(r.coverage_after, 0):.0%} ({r.reason})")
    progress(6, f"campaign: {result.message}")
    return {"id": result.campaign.id, "message": result.message, "report": result.report,
            "distance_m": round(result.distance_m, 1), "duration_s": round(result.duration_s, 1),
            "rooms": [{"room": r.room, "outcome": r.outcome, "reason": r.reason,
                       "coverage_before": round(r.coverage_before, 3), "coverage_after": round(r.coverage_after, 3),
                       "viewpoints": f"{r.viewpoints_driven}/{len(r.viewpoints)}", "distance_m": round(r.distance_m, 1)}
                      for r in result.campaign.rooms]}


def wait_for_missions(database, count, timeout=30.0):
    """The database once it holds ``count`` missions (or after ``timeout`` s: as it is)."""
    from birs_planner import bim
    deadline = time.time() + timeout
    building = bim.read(database)
    while len(building.missions) < count and time.time() < deadline:
        time.sleep(0.5)
        building = bim.read(database)
    return building


def write_plot(out, building, samples, report):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from birs_planner.grid import rasterize as bim_grid
    g = bim_grid.rasterize(building)
    x0, y0 = g.origin
    extent = (x0, x0 + g.width * g.resolution, y0, y0 + g.height * g.resolution)
    fig, ax = plt.subplots(figsize=(15, 9), dpi=110)
    ax.imshow(bim_grid.class_image(g), extent=extent, interpolation="nearest")
    for r in building.rooms:
        ax.text(r.center[0], r.center[1], r.name, ha="center", va="center", fontsize=7,
                color="darkred" if r.hazard_level == "high" else "dimgray")
    colours = ("tab:orange", "tab:purple")
    for k, route in enumerate(report["routes"]):
        a, b = route["samples"]
        s = np.array(samples[a:b])
        if len(s):
            ax.plot(s[:, 1], s[:, 2], "-", color=colours[k % 2], lw=2.2,
                    label=f"{route['from']} -> {route['to']} ground truth (W={route['total_weight']:g})")
            ax.plot(s[:, 4], s[:, 5], "--", color="k", lw=0.8,
                    label="AMCL estimate" if k == 0 else None)
    for c in report["changes"]:
        ax.plot(*c["center"], "rs", ms=10, mfc="none", mew=2, label="map change found")
    for e in report["equipment"]:
        ax.plot(*e["estimate"], "g^", ms=9, label="equipment (UWB estimate)")
        if e["truth"]:
            ax.plot(*e["truth"], "k+", ms=12, mew=2)
    handles, labels = ax.get_legend_handles_labels()
    unique = dict(zip(labels, handles))
    ax.legend(unique.values(), unique.keys(), loc="upper center", fontsize=8, ncol=3, bbox_to_anchor=(0.5, -0.08))
    loc = report.get("localization", {})
    ax.set_title(f"BIRS demo: routes, AMCL vs ground truth (mean error {loc.get('mean_error_m', float('nan'))} m)")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    fig.subplots_adjust(left=0.05, right=0.98, top=0.94, bottom=0.2)
    fig.savefig(os.path.join(out, "plot.png"))
    plt.close(fig)


def write_markdown(out, report):
    lines = ["# BIRS demo report", "",
             f"Scenario date (scan ages): {report['now']}; stack ready in {report['startup_s']} s.", "",
             "## Routes", "", "| route | rooms | weight | warning | avoided hazards | distance (m) | sim time (s) |",
             "|---|---|---|---|---|---|---|"]
    for r in report["routes"]:
        lines.append(f"| {r['from']} → {r['to']} | {' → '.join(r['rooms'])} | {r['total_weight']:g} | "
                     f"{'yes' if r['warning'] else 'no'} | {', '.join(r['avoided_hazards']) or '-'} | "
                     f"{r.get('distance_m', '-')} | {r.get('duration_s', '-')} |")
    lines += ["", f"Return route differs from the outbound one: **{report['return_differs']}**.", "",
              "Planner messages:", ""] + [f"- {r['message']}" for r in report["routes"]]
    loc = report.get("localization", {})
    lines += ["", "## Localization (vs ground truth)", "",
              f"Source: {loc.get('source')}; {loc.get('samples', 0)} samples; mean position error "
              f"{loc.get('mean_error_m')} m, max {loc.get('max_error_m')} m; mean heading error "
              f"{loc.get('mean_heading_error_deg')}°.", "", "## Map changes found", ""]
    for c in report["changes"] or [{"kind": "none"}]:
        if c["kind"] == "none":
            lines.append("- none")
        else:
            lines.append(f"- {c['kind']} at {c['center']} ({c['size'][0]} × {c['size'][1]} m) in {c['room'] or '-'}: "
                         f"{c['error_m']} m from the true {c['nearest_true_obstacle']}")
    lines += ["", "## Equipment (UWB)", "", "The survey's estimates:", "",
              "| id | name | estimate | truth | error (m) | room | expected room |", "|---|---|---|---|---|---|---|"]
    for e in report["equipment"]:
        lines.append(f"| {e['id']} | {e['name']} | {e['estimate']} | {e['truth']} | {e['error_m']} | {e['room']} | "
                     f"{e['expected_room']} |")
    db = report["database"]
    lines += ["", "The database at the end of the demo (re-read from the file):", "",
              "| id | name | position | error (m) | quality | sd (m) | ranges | room | expected room | stamp | is |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for e in db["equipment"]:
        lines.append(f"| {e['id']} | {e['name']} | {e.get('position', '-')} | {e.get('error_m', '-')} | "
                     f"{e.get('quality') or '-'} | {e.get('sd_m', '-')} | {e.get('n_ranges', '-')} | {e.get('room', '-')} | "
                     f"{e.get('expected_room', '-')} | {e.get('stamp', '-')} | {e['in_database']} |")
    lines += ["", "Database check: " + ("**passed** (every item within 0.3 m of the truth and in its room, every "
                                        "date written within the scenario, no room of another storey touched)."
                                        if not db["problems"] else "**failed**:"), ""]
    lines += [f"- {text}" for text in db["problems"]]
    campaign = report.get("campaign")
    if campaign:
        lines += ["", "## Scan campaign (every room scanned more than 30 days ago or seen less than 80 %)", "",
                  campaign["message"] + ".", "",
                  "| room | outcome | coverage before → after | viewpoints driven | distance (m) | why |",
                  "|---|---|---|---|---|---|"]
        for r in campaign["rooms"]:
            before, after = (f"{v:.0%}" if v >= 0 else "–" for v in (r["coverage_before"], r["coverage_after"]))
            lines.append(f"| {r['room']} | {r['outcome']} | {before} → {after} | {r['viewpoints']} | "
                         f"{r['distance_m']} | {r['reason']} |")
    lines += ["", "## Pictures", "", "![plot](plot.png)", ""] + [
        f"![{name}](rviz_{name}.png)" for name in report["screenshots"]]
    with open(os.path.join(out, "report.md"), "w") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    sys.exit(main())
