"""rviz markers for the building (rooms, doors) and for semantic routes (no rospy)."""
from geometry_msgs.msg import Point, Vector3
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from birs_planner import bim
from birs_planner.planning.hypergraph import scan_age_days

HAZARD_COLOURS = {"high": (0.9, 0.1, 0.1, 1.0), "low": (1.0, 0.6, 0.0, 1.0), "none": (0.2, 0.4, 0.8, 0.9)}


def _marker(ns, mid, mtype, frame_id, stamp, colour, scale=(0.05, 0.05, 0.05)):
    m = Marker(ns=ns, id=mid, type=mtype, action=Marker.ADD)
    m.header.frame_id = frame_id
    if stamp is not None:
        m.header.stamp = stamp
    m.pose.orientation.w = 1.0
    m.scale = Vector3(*scale)
    m.color = ColorRGBA(*colour)
    return m


def scan_age_colour(age_days, weights):
    """Green = scanned recently, yellow = medium, red = old or never (what needs scanning)."""
    if age_days != age_days or age_days > weights.scan_old_above_days:  # NaN = never
        return (0.85, 0.2, 0.2, 1.0)
    if age_days < weights.scan_recent_below_days:
        return (0.2, 0.7, 0.2, 1.0)
    return (0.9, 0.75, 0.1, 1.0)


def building_markers(building, frame_id="map", stamp=None, now=None, storey=None):
    """Rooms (outline coloured by scan age, label), doors (swing arrow) and door-less passages
    (a line across their free width) of ``storey`` (default: the building's active storey)."""
    now = now or bim.now_utc()
    storey = building.storey_name() if storey is None else storey
    out = MarkerArray()
    clear = Marker(ns="rooms", action=Marker.DELETEALL)  # another storey's markers go
    clear.header.frame_id = frame_id
    out.markers.append(clear)
    for i, room in enumerate(building.rooms_on(storey)):
        outline = _marker("rooms", i, Marker.LINE_STRIP, frame_id, stamp,
                          scan_age_colour(scan_age_days(room.last_scan, now), building.weights), (0.08, 0, 0))
        outline.points = [Point(x, y, 0.02) for x, y in room.footprint + room.footprint[:1]]
        out.markers.append(outline)
        label = _marker("room_names", i, Marker.TEXT_VIEW_FACING, frame_id, stamp,
                        HAZARD_COLOURS.get(room.hazard_level, HAZARD_COLOURS["none"]), (0, 0, 0.6))
        label.pose.position = Point(room.center[0], room.center[1], 0.5)
        hazard = f"\n[{room.hazard_level} hazard]" if room.hazard_level != "none" else ""
        label.text = f"{room.label}{hazard}"
        out.markers.append(label)
    for i, door in enumerate(d for d in building.doors if d.storey == storey):
        arrow = _marker("doors", i, Marker.ARROW, frame_id, stamp, (0.55, 0.3, 0.1, 1.0), (0.06, 0.15, 0.15))
        x, y = door.center[0], door.center[1]
        sx, sy = door.swing_direction
        arrow.points = [Point(x, y, 0.1), Point(x + 0.6 * sx, y + 0.6 * sy, 0.1)]
        out.markers.append(arrow)
    for i, p in enumerate(p for p in building.passages if p.storey == storey):
        line = _marker("passages", i, Marker.LINE_LIST, frame_id, stamp, (0.1, 0.75, 0.3, 1.0), (0.1, 0, 0))
        ax, ay = -p.normal[1] * p.width / 2, p.normal[0] * p.width / 2
        line.points = [Point(p.center[0] - ax, p.center[1] - ay, 0.1), Point(p.center[0] + ax, p.center[1] + ay, 0.1)]
        out.markers.append(line)
    return out


def route_markers(route, frame_id="map", stamp=None):
    out = MarkerArray()
    colour = (1.0, 0.55, 0.0, 1.0) if not route.warning else (0.9, 0.1, 0.1, 1.0)
    line = _marker("semantic_route", 0, Marker.LINE_STRIP, frame_id, stamp, colour, (0.12, 0, 0))
    line.points = [Point(x, y, 0.05) for x, y in route.waypoints]
    out.markers.append(line)
    for i, (x, y) in enumerate(route.waypoints):
        dot = _marker("semantic_waypoints", i, Marker.SPHERE, frame_id, stamp, (1.0, 0.9, 0.0, 1.0), (0.4, 0.4, 0.4))
        dot.pose.position = Point(x, y, 0.1)
        out.markers.append(dot)
    clear = Marker(ns="semantic_waypoints", action=Marker.DELETEALL)
    clear.header.frame_id = frame_id
    out.markers.insert(0, clear)
    return out


#: Viewpoint colours by the room's outcome: to come (blue), under way (yellow), done (green),
#: target not reached (orange), skipped, timed out or cancelled (red).
CAMPAIGN_COLOURS = {"pending": (0.2, 0.5, 0.95, 1.0), "active": (1.0, 0.85, 0.0, 1.0), "done": (0.2, 0.75, 0.2, 1.0),
                    "target not reached": (1.0, 0.55, 0.0, 1.0)}
CAMPAIGN_ENDED_BADLY = (0.9, 0.15, 0.15, 1.0)


def campaign_markers(campaign, building, frame_id="map", stamp=None):
    """A scan campaign (model.campaign.Campaign) for rviz: each room's viewpoints (spheres in the
    colour of the room's outcome) joined in visiting order, and the room's number in the tour.
    ``campaign`` None: only the clearing (the stack is on another storey than the campaign's)."""
    out = MarkerArray()
    clear = Marker(ns="campaign_viewpoints", action=Marker.DELETEALL)
    clear.header.frame_id = frame_id
    out.markers.append(clear)
    if campaign is None:
        return out
    rooms = {r.id: r for r in building.rooms}
    for i, turn in enumerate(campaign.rooms):
        colour = CAMPAIGN_COLOURS.get(turn.outcome, CAMPAIGN_ENDED_BADLY)
        for k, (x, y) in enumerate(turn.viewpoints):
            dot = _marker("campaign_viewpoints", i * 100 + k, Marker.SPHERE, frame_id, stamp, colour, (0.35, 0.35, 0.35))
            dot.pose.position = Point(x, y, 0.15)
            out.markers.append(dot)
        if len(turn.viewpoints) > 1:
            path = _marker("campaign_viewpoints", i * 100 + 99, Marker.LINE_STRIP, frame_id, stamp, colour, (0.05, 0, 0))
            path.points = [Point(x, y, 0.15) for x, y in turn.viewpoints]
            out.markers.append(path)
        room = rooms.get(turn.room_id)
        if room is not None:
            label = _marker("campaign_viewpoints", i * 100 + 98, Marker.TEXT_VIEW_FACING, frame_id, stamp, colour,
                            (0, 0, 0.9))
            label.pose.position = Point(room.center[0], room.center[1], 1.2)
            label.text = f"{i + 1}. {turn.outcome}"
            out.markers.append(label)
    return out
