"""The mission report: what the robot saw, for a site supervisor.

    report = build_report(building)                       # a dict: report.json
    files = write_report(building, "out/report")          # report.html + report.json

For each mission (bim.Mission: a NavigateToRoom goal or a survey) it lists the rooms visited
with entry and exit times, the laser coverage per room, the distance, the time and the
localization quality; then the findings (map changes and located equipment, as the BCF export
has them) and every room's coverage over all missions; then the scan campaigns (each room's turn:
how it ended and why, its coverage before and after). ``report.html`` is one self-contained
file (pictures inline): the storey's map with each room shaded by its coverage and the findings
marked, then the tables; ``pictures`` (e.g. the demo's rviz screenshots) are appended.
"""
import base64
import datetime as _dt
import html
import io
import json
import os

from birs_planner import bim
from birs_planner.model.campaign import DONE, NOT_REACHED, SKIPPED

from birs_planner.reporting import bcf_export
from birs_planner.common.atomic_file import ensure_directory, write_bytes

HTML_FILE, JSON_FILE = "report.html", "report.json"
#: Map resolution of the report's picture (m): a 200 m floor stays a few million cells.
MAP_RESOLUTION = 0.1


def _time(t):
    return bim.format_time(t) if t is not None else ""


def _percent(fraction):
    if fraction is None:
        return "–"
    return "< 1 %" if 0 < fraction < 0.005 else f"{100.0 * fraction:.0f} %"


def _clock(iso):
    """An ISO time as people read it in a table: date and time to the second, UTC."""
    return iso[:19].replace("T", " ") if iso else ""


def _campaign(c, label):
    """One scan campaign of the report: the request, how it went and each room's turn."""
    duration = (c.ended - c.started).total_seconds() if c.started is not None and c.ended is not None else None
    return {
        "id": c.id, "storey": c.storey, "state": c.state, "message": c.message,
        "started": _time(c.started), "ended": _time(c.ended),
        "duration_s": None if duration is None else round(max(0.0, duration), 1),
        "older_than_days": c.older_than_days, "coverage_target": c.coverage_target, "robots": list(c.robots),
        "distance_m": round(c.distance_m, 2), "report": c.report, "counts": c.counts(),
        "rooms": [{"room_id": r.room_id, "room": label(r.room_id), "robot": r.robot, "outcome": r.outcome,
                   "reason": r.reason, "coverage_before": r.coverage_before, "coverage_after": r.coverage_after,
                   "predicted": r.predicted, "viewpoints_driven": r.viewpoints_driven,
                   "viewpoints_planned": len(r.viewpoints), "distance_m": round(r.distance_m, 2),
                   "started": _time(r.started), "ended": _time(r.ended)}
                  for r in c.rooms],
    }


def _chosen_campaigns(building, campaign_id):
    """The building's campaigns, or only ``campaign_id`` (KeyError naming the known ids if unknown)."""
    if campaign_id is None:
        return list(building.campaigns)
    chosen = [c for c in building.campaigns if c.id == campaign_id]
    if not chosen:
        known = ", ".join(c.id for c in building.campaigns) or "none"
        raise KeyError(f"no scan campaign {campaign_id!r} in the building (its campaigns: {known})")
    return chosen


def build_report(building, now=None, storey=None, found=None, campaign_id=None):
    """The report as plain data (what report.json holds). ``found``: bcf_export.findings(building),
    when the caller has them already; ``campaign_id``: list only that scan campaign (KeyError if
    the building has none of that id), the missions and rooms stay all of them."""
    campaigns = _chosen_campaigns(building, campaign_id)  # an unknown id fails before the rest is gathered
    storey = building.storey_name() if storey is None else storey
    rooms = {r.id: r for r in building.rooms}

    def label(room_id):
        r = rooms.get(room_id)
        return r.label if r is not None else room_id

    missions = []
    for m in building.missions:
        cover = {c.room_id: c for c in m.coverage}
        missions.append({
            "id": m.id, "kind": m.kind, "goal": m.goal, "outcome": m.outcome, "message": m.message,
            "started": _time(m.started), "ended": _time(m.ended), "duration_s": round(m.duration_s, 1),
            "distance_m": round(m.distance_m, 2),
            "localization": {"position_std_mean_m": m.position_std_mean, "position_std_max_m": m.position_std_max,
                             "error_mean_m": m.error_mean, "error_max_m": m.error_max},
            "visits": [{"room_id": v.room_id, "room": label(v.room_id), "entered": _time(v.entered),
                        "exited": _time(v.exited),
                        "coverage_mission": cover[v.room_id].mission if v.room_id in cover else None,
                        "coverage_total": cover[v.room_id].total if v.room_id in cover else None}
                       for v in m.visits],
            "coverage": [{"room_id": c.room_id, "room": label(c.room_id), "mission": c.mission, "total": c.total}
                         for c in m.coverage],
        })
    findings = [{"bcf_topic_guid": bcf_export.finding_guid(building, f), "kind": f.kind, "title": f.title, "description": f.description,
                 "x": round(f.center[0], 3), "y": round(f.center[1], 3), "storey": f.storey,
                 "room": label(f.space_guid) if f.space_guid else "",  # room ids are the IfcSpaces' GlobalIds
                 "date": _time(f.date)}
                for f in (bcf_export.findings(building) if found is None else found)]
    return {
        "building": building.name, "storey": storey,
        "generated": bim.format_time(now or _dt.datetime.now(_dt.timezone.utc)),
        "rooms": [{"id": r.id, "name": r.name, "label": r.label, "area_m2": round(r.area_m2, 2),
                   "coverage": r.coverage, "last_scan": _time(r.last_scan)} for r in building.rooms_on(storey)],
        "missions": missions,
        "findings": findings,
        "campaigns": [_campaign(c, label) for c in campaigns],
    }


def map_png(building, storey, cache_dir=None, found=None):
    """PNG bytes: the storey's BIM map, each room shaded by its coverage over all missions (red 0 %
    to green 100 %, hatched when never measured), labelled with it, the findings marked."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon as PolygonPatch
    from birs_planner.grid.rasterize import class_image, rasterize
    grid = rasterize(building, resolution=MAP_RESOLUTION, storey=storey, cache_dir=cache_dir)
    x0, y0 = grid.origin
    extent = (x0, x0 + grid.width * grid.resolution, y0, y0 + grid.height * grid.resolution)
    aspect = grid.height / max(grid.width, 1)
    fig, ax = plt.subplots(figsize=(12, max(4.0, 12 * aspect + 1.0)), dpi=100)
    ax.imshow(class_image(grid), extent=extent, interpolation="nearest")
    colours = plt.get_cmap("RdYlGn")
    for r in building.rooms_on(storey):
        if len(r.footprint) < 3:
            continue
        if r.coverage is None:
            patch = PolygonPatch(r.footprint, closed=True, facecolor="none", edgecolor="grey", hatch="//", lw=0.5)
        else:
            patch = PolygonPatch(r.footprint, closed=True, facecolor=colours(r.coverage), alpha=0.45,
                                 edgecolor="black", lw=0.5)
        ax.add_patch(patch)
        ax.text(r.center[0], r.center[1], f"{r.name}\n{_percent(r.coverage)}", ha="center", va="center", fontsize=7)
    for f in bcf_export.findings(building) if found is None else found:
        if f.storey != storey:
            continue
        marker, colour = ("o", "tab:blue") if f.kind == "equipment" else ("X", "red")
        ax.plot(*f.center, marker=marker, color=colour, markersize=10, markeredgecolor="white")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"{building.name}, {storey or 'no storey'}: laser coverage per room; "
                 "red X = map change, blue dot = equipment")
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    plt.close(fig)
    return buffer.getvalue()


def _img(png, alt):
    return (f'<img alt="{html.escape(alt)}" src="data:image/png;base64,'
            f'{base64.b64encode(png).decode()}" style="max-width:100%">')


def _table(headers, rows):
    head = "".join(f"<th>{html.escape(h)}</th>" for h in headers)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in row) + "</tr>" for row in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def _metres(value):
    return "–" if value is None else f"{value:.2f} m"


def _campaign_html(c):
    """A campaign's heading line and its table of rooms, one row per room's turn."""
    counts = c["counts"]
    tally = [f"{counts.get(DONE, 0)} done", f"{counts.get(NOT_REACHED, 0)} {NOT_REACHED}",
             f"{sum(counts.get(s, 0) for s in SKIPPED)} skipped"]
    # turns that ended otherwise (timed out, cancelled) or are still to come are named too
    tally += [f"{n} {outcome}" for outcome, n in counts.items() if outcome not in (DONE, NOT_REACHED) + SKIPPED]
    heading = (f"<h3>Campaign {html.escape(c['id'])}: {html.escape(c['state'])}</h3>"
               f"<p>Storey {html.escape(c['storey'] or '(none)')}; coverage target {_percent(c['coverage_target'])}; "
               f"started {html.escape(_clock(c['started']) or '–')}, ended {html.escape(_clock(c['ended']) or '–')}; "
               f"rooms: {html.escape(', '.join(tally))}"
               + (f"; {html.escape(c['message'])}" if c["message"] else "") + "</p>")
    return heading + _table(
        ["room", "robot", "outcome", "why", "coverage before", "coverage after", "predicted",
         "viewpoints driven / planned", "distance"],
        [[r["room"], r["robot"], r["outcome"], r["reason"], _percent(r["coverage_before"]),
          _percent(r["coverage_after"]), _percent(r["predicted"]),
          f"{r['viewpoints_driven']} / {r['viewpoints_planned']}", _metres(r["distance_m"])] for r in c["rooms"]])


def render_html(report, map_picture=None, pictures=()):
    """report.html text from :func:`build_report`'s dict; ``pictures``: [(caption, PNG bytes)]."""
    parts = [f"<h1>Mission report: {html.escape(report['building'])}</h1>",
             f"<p>Storey {html.escape(report['storey'] or '(none)')}; generated {html.escape(_clock(report['generated']))} "
             "UTC (all times UTC); "
             f"{len(report['missions'])} mission(s), {len(report['findings'])} finding(s)"
             + (f", {len(report['campaigns'])} scan campaign(s)" if report["campaigns"] else "") + ".</p>"]
    if map_picture is not None:
        parts.append(_img(map_picture, "map with coverage per room"))
    parts.append("<h2>Missions</h2>")
    if not report["missions"]:
        parts.append("<p>No mission recorded yet.</p>")
    for m in report["missions"]:
        loc = m["localization"]
        parts.append(f"<h3>{html.escape(m['kind'])} to {html.escape(m['goal'])}: {html.escape(m['outcome'])}</h3>")
        parts.append(_table(["started", "ended", "time", "distance", "AMCL std mean / max", "error mean / max",
                             "message"],
                            [[_clock(m["started"]), _clock(m["ended"]), f"{m['duration_s']:.0f} s", f"{m['distance_m']:.1f} m",
                              f"{_metres(loc['position_std_mean_m'])} / {_metres(loc['position_std_max_m'])}",
                              f"{_metres(loc['error_mean_m'])} / {_metres(loc['error_max_m'])}", m["message"]]]))
        parts.append("<p>Rooms visited</p>")
        parts.append(_table(["room", "entered", "exited", "coverage (mission)", "coverage (total)"],
                            [[v["room"], _clock(v["entered"]), _clock(v["exited"]), _percent(v["coverage_mission"]),
                              _percent(v["coverage_total"])] for v in m["visits"]]))
        seen_only = [c for c in m["coverage"] if c["room_id"] not in {v["room_id"] for v in m["visits"]}]
        if seen_only:
            parts.append("<p>Also seen (not entered)</p>")
            parts.append(_table(["room", "coverage (mission)", "coverage (total)"],
                                [[c["room"], _percent(c["mission"]), _percent(c["total"])] for c in seen_only]))
    if report["campaigns"]:
        parts.append("<h2>Scan campaigns</h2>")
        parts.extend(_campaign_html(c) for c in report["campaigns"])
    parts.append("<h2>Findings</h2>")
    parts.append(_table(["kind", "title", "room", "x", "y", "date"],
                        [[f["kind"].replace("_", " "), f["title"], f["room"], f"{f['x']:.2f}", f"{f['y']:.2f}",
                          _clock(f["date"])] for f in report["findings"]]) if report["findings"] else "<p>None.</p>")
    parts.append("<h2>Rooms: coverage over all missions</h2>")
    parts.append(_table(["room", "name", "area", "coverage", "last scan"],
                        [[r["label"], r["name"], f"{r['area_m2']:.1f} m²", _percent(r["coverage"]), _clock(r["last_scan"])]
                         for r in report["rooms"]]))
    for caption, png in pictures:
        parts.append(f"<h2>{html.escape(caption)}</h2>{_img(png, caption)}")
    style = ("body{font-family:sans-serif;margin:2em;max-width:1200px}table{border-collapse:collapse;margin:.5em 0}"
             "td,th{border:1px solid #bbb;padding:2px 8px;text-align:left}th{background:#eee}")
    return (f"<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>BIRS mission report: "
            f"{html.escape(report['building'])}</title><style>{style}</style></head><body>"
            + "\n".join(parts) + "</body></html>\n")


def report_files(building, now=None, pictures=(), cache_dir=None, found=None, campaign_id=None):
    """{file name: bytes} of the report, built in memory (nothing written); ``campaign_id``: as
    :func:`build_report`."""
    found = bcf_export.findings(building) if found is None else found
    report = build_report(building, now, found=found, campaign_id=campaign_id)
    picture = map_png(building, report["storey"], cache_dir=cache_dir, found=found)
    return {JSON_FILE: (json.dumps(report, indent=1, ensure_ascii=False) + "\n").encode(),
            HTML_FILE: render_html(report, picture, pictures).encode()}


def write_report(building, directory, now=None, pictures=(), cache_dir=None, campaign_id=None):
    """Write report.html and report.json into ``directory`` (created), each atomically; returns
    their paths. ``campaign_id``: as :func:`build_report` (nothing written when unknown)."""
    files = report_files(building, now, pictures, cache_dir, campaign_id=campaign_id)
    ensure_directory(directory)
    paths = []
    for name, data in files.items():
        path = os.path.join(directory, name)
        write_bytes(path, data)
        paths.append(path)
    return paths
