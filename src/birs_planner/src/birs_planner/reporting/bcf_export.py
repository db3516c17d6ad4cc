"""What the robot found, as BCF topics for the BIM team (buildingSMART BCF-XML, ``.bcfzip``).

One topic per map change (a new obstacle, a missing element) and one per located equipment
item of a building model (usually the BIRS database after a mission). Written with
IfcOpenShell's BCF library (``bcf-client``: ``bcf.v2`` for BCF 2.1, the default, ``bcf.v3``
for 3.0). Each topic has:

* a title and a description: what, where (room, coordinates in the IFC's world frame, m), when,
  its size or the position's estimated error;
* TopicType, TopicStatus ("Open"), labels ("BIRS", the kind, the room), CreationDate (when the
  robot first saw it, so the same finding always gives the same file) and CreationAuthor;
* one viewpoint: a plan view of the finding's storey, as a floor plan is drawn. A clipping plane
  (BCF ClippingPlanes) cuts the model PLAN_CUT above the finding's floor, and lower when the next
  storey starts sooner (CLEARANCE under its elevation): the storeys above, the roof and ceilings
  are cut away. An orthogonal camera just under that plane looks straight down, framing the
  finding. Only the storey's elements and spaces are visible (storey_components), so a model
  without floor slabs does not show the storey below. What a BIM tool shows is the storey's
  floor, its cut walls, doors and furniture. The selection (what a BIM tool highlights) is the
  IfcSpace the finding is in and, for a missing element, the element the model has there;
* a snapshot PNG: the BIM map around the finding with it marked in red.

GUIDs (project, topics, viewpoints) are name-based UUIDs (uuid5) of the building and the
finding's id: exporting twice gives the same topic GUIDs, so a BIM tool that imports the file
again updates its topics instead of adding copies.
"""
from dataclasses import dataclass
import datetime as _dt
import math
import os
from pathlib import Path
from typing import Optional, Tuple
import uuid

import numpy as np

from birs_planner.common.atomic_file import write_bytes
from birs_planner.model.equipment import UNCERTAINTY_NAME, has_covariance, uncertainty_m

BCF_VERSIONS = ("2.1", "3.0")
DEFAULT_AUTHOR = "birs@robot.site"
#: m above the finding's floor where a viewpoint cuts the model (a floor plan's cut: walls,
#: doors and furniture are shown, ceilings and whatever is above are not)
PLAN_CUT = 1.5
#: m under the next storey's elevation the cut stays at least (its floor slab lies under it)
CLEARANCE = 0.5
#: m under the cut of the viewpoint's camera
CAMERA_UNDER_CUT = 0.01
#: smallest width (m) of the ground a viewpoint and a snapshot show
MIN_VIEW_WIDTH = 10.0
#: snapshot resolution: pixels per metre (the map's cells are enlarged to it)
SNAPSHOT_PX_PER_M = 60
#: categories of the elements a missing-element change can be the absence of
EXPECTED_CATEGORIES = ("wall", "curtain_wall", "window", "door", "column")
TOPIC_TYPES = {"new_obstacle": "Issue", "missing_element": "Issue", "equipment": "Information"}
TOPIC_STATUS = "Open"
_NAMESPACE = uuid.UUID("5b1f3c2e-7d1a-4c55-9a0e-2f4b7c9d8e61")  # BIRS findings (fixed forever)
_MARK = (220, 20, 20)


@dataclass(frozen=True)
class Finding:
    """One thing the robot found, ready to become a topic."""

    key: str  #: "change/<id>" or "equipment/<id>": what the GUIDs are made from
    kind: str  #: "new_obstacle", "missing_element" or "equipment"
    title: str
    description: str
    center: Tuple[float, float]  #: m, the IFC's world frame (= the BIRS map frame)
    floor_z: float  #: m, elevation of its storey
    cut_z: float  #: m, the viewpoint's clipping plane (see plan_cut)
    storey: str
    extent: Tuple[float, float]  #: m, the box marked (a change's size; 2 x the error of an item)
    space_guid: str  #: GlobalId of the IfcSpace it is in ("" outside every room)
    element_guid: str  #: for a missing element: GlobalId of the element the model has there
    date: Optional[_dt.datetime]
    labels: Tuple[str, ...]


#: m: a finding outside every room (in a wall) belongs to the nearest room this close
NEAREST_ROOM = 1.0


def _room_of(building, room_id, x, y, storey):
    """The finding's room: the one the merger or the locator gave, else the one at (x, y), else
    the nearest within NEAREST_ROOM (a missing wall lies between rooms)."""
    room = building.room_by_id(room_id) if room_id else None
    return room if room is not None else building.room_or_nearest(x, y, storey, NEAREST_ROOM)


def _where(room, x, y, storey):
    place = f"in room {room.label}" if room is not None else "outside every room"
    return f"{place} (storey {storey or '-'}), at x = {x:.2f} m, y = {y:.2f} m"


def _when(date):
    return date.astimezone(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC") if date else "at an unknown time"


def expected_element(building, change, storey):
    """The element of ``storey`` whose footprint overlaps the missing-element ``change``'s box
    most (None when none does): the wall, window or column the model has where the scans saw
    through."""
    (cx, cy), (w, h) = change.center, change.size
    pad = 0.1  # the change is cells the scans cleared: the element's faces may lie just outside
    x0, x1, y0, y1 = cx - w / 2 - pad, cx + w / 2 + pad, cy - h / 2 - pad, cy + h / 2 + pad
    best, best_area = None, 0.0
    for element in building.elements_on(storey):
        if element.category not in EXPECTED_CATEGORIES or element.mesh is None or not len(element.mesh.vertices):
            continue
        (ex0, ey0), (ex1, ey1) = element.mesh.vertices[:, :2].min(axis=0), element.mesh.vertices[:, :2].max(axis=0)
        area = max(0.0, min(x1, ex1) - max(x0, ex0)) * max(0.0, min(y1, ey1) - max(y0, ey0))
        if area > best_area:
            best, best_area = element, area
    return best


def plan_cut(building, storey):
    """(floor z, cut z) of a plan view of ``storey``: PLAN_CUT above its floor, at most CLEARANCE
    under the next storey's elevation (never under a fifth of the way to it)."""
    level = building.storey(storey) if storey else None
    floor = level.elevation if level is not None else 0.0
    above = [s.elevation for s in building.storeys if s.elevation > floor + 0.5]
    cut = floor + PLAN_CUT
    if above:
        gap = min(above) - floor
        cut = floor + min(PLAN_CUT, max(gap - CLEARANCE, gap / 5))
    return floor, cut


def findings(building):
    """The map changes and the located equipment of ``building``, as Findings sorted by key."""
    out = []
    active = building.storey_name()
    for change in building.changes:
        (x, y), (w, h) = change.center, change.size
        room = _room_of(building, change.room_id, x, y, active)
        storey = room.storey if room is not None else active
        floor_z, cut_z = plan_cut(building, storey)
        element = expected_element(building, change, storey) if change.kind == "missing_element" else None
        what = "New obstacle" if change.kind == "new_obstacle" else "Missing element"
        if change.kind == "new_obstacle":
            detail = (f"The robot's laser scans found an obstacle the BIM does not have: {w:.2f} m x {h:.2f} m "
                      f"({change.cells} cells).")
        else:
            expected = (f"{element.ifc_class} {element.name or element.id} (GlobalId {element.id})"
                        if element is not None else "an element")
            detail = (f"The robot's laser beams passed where the BIM has {expected}: {w:.2f} m x {h:.2f} m "
                      f"seen free ({change.cells} cells).")
        seen = f"First seen {_when(change.first_seen)}" + (
            f", last seen {_when(change.last_seen)}" if change.last_seen and change.last_seen != change.first_seen else "")
        description = f"{detail} Where: {_where(room, x, y, storey)}. {seen}. BIRS map change {change.id}."
        out.append(Finding(
            key=f"change/{change.id}", kind=change.kind,
            title=f"{what} {'in ' + room.label if room is not None else 'outside the rooms'} ({change.id})",
            description=description, center=(float(x), float(y)), floor_z=floor_z,
            cut_z=cut_z,
            storey=storey, extent=(max(float(w), 0.1), max(float(h), 0.1)),
            space_guid=room.id if room is not None else "", element_guid=element.id if element is not None else "",
            date=change.first_seen or change.last_seen,
            labels=("BIRS", what.lower(), room.label) if room is not None else ("BIRS", what.lower())))
    for item in building.equipment:
        x, y, z = item.position
        room = _room_of(building, item.room_id, x, y, active)
        storey = room.storey if room is not None else active
        floor_z, cut_z = plan_cut(building, storey)
        error = uncertainty_m(item.covariance_xy) if has_covariance(item.covariance_xy) else 0.0
        if not math.isfinite(error):
            error = 0.0
        accuracy = (f"uncertainty {error:.2f} m ({UNCERTAINTY_NAME}), from {item.n_ranges} UWB ranges, quality "
                    f"{item.quality}" if item.n_ranges else f"position from {item.source}")
        description = (f"Equipment {item.name or item.id} (UWB tag {item.id}) located {_where(room, x, y, storey)}, "
                       f"{z:.2f} m above the floor; {accuracy}. Located {_when(item.stamp)}.")
        out.append(Finding(
            key=f"equipment/{item.id}", kind="equipment",
            title=f"Equipment {item.name or item.id} {'in ' + room.label if room is not None else 'outside the rooms'}",
            description=description, center=(float(x), float(y)), floor_z=floor_z,
            cut_z=cut_z,
            storey=storey, extent=(max(2 * error, 0.6),) * 2, space_guid=room.id if room is not None else "",
            element_guid="", date=item.stamp,
            labels=("BIRS", "equipment", room.label) if room is not None else ("BIRS", "equipment")))
    return sorted(out, key=lambda f: f.key)


def finding_guid(building, finding, what="topic"):
    """The stable GUID of ``finding``'s topic (or its "viewpoint") in ``building``'s BCF project."""
    return str(uuid.uuid5(_NAMESPACE, f"{building.name}/{what}/{finding.key}"))


def view_width(finding):
    """m of ground the viewpoint and the snapshot show: the finding and some room around it."""
    return max(MIN_VIEW_WIDTH, 2.0 * max(finding.extent))


# -- snapshots ----------------------------------------------------------------------------------
class Snapshots:
    """PNG crops of the BIM map around findings (one rasterized grid per storey, made on demand)."""

    def __init__(self, building, resolution=0.05, cache_dir=None):
        self.building, self.resolution, self.cache_dir = building, resolution, cache_dir
        self._pictures = {}

    def _picture(self, storey):
        if storey not in self._pictures:
            from birs_planner.grid.rasterize import class_image, rasterize
            grid = rasterize(self.building, resolution=self.resolution, storey=storey, cache_dir=self.cache_dir)
            self._pictures[storey] = (grid, class_image(grid))
        return self._pictures[storey]

    def png(self, finding):
        """PNG bytes: the map ``view_width`` across around ``finding``, north up, the finding's
        box outlined in red (an equipment item gets a cross at its estimate too)."""
        from birs_planner.common.png import encode_png
        grid, image = self._picture(finding.storey)
        res, (ox, oy) = grid.resolution, grid.origin
        half = view_width(finding) / 2.0
        cx, cy = finding.center
        n = int(round(2 * half / res))
        col0, row0 = int(math.floor((cx - half - ox) / res)), int(math.floor((cy - half - oy) / res))
        crop = np.full((n, n, 3), 215, dtype=np.uint8)  # off the map: unknown grey
        h, w = grid.occupancy.shape
        r0, r1, c0, c1 = max(row0, 0), min(row0 + n, h), max(col0, 0), min(col0 + n, w)
        if r0 < r1 and c0 < c1:  # class_image's top row is the grid's last (north)
            crop[n - (r1 - row0):n - (r0 - row0), c0 - col0:c1 - col0] = image[h - r1:h - r0, c0:c1]
        scale = max(1, int(round(SNAPSHOT_PX_PER_M * res)))
        picture = np.repeat(np.repeat(crop, scale, axis=0), scale, axis=1)
        px_per_m = scale / res
        size = picture.shape[0]

        def px(x, y):  # world -> picture (column, row), north up
            return (x - (cx - half)) * px_per_m, size - (y - (cy - half)) * px_per_m
        ex, ey = finding.extent
        left, top = px(cx - ex / 2, cy + ey / 2)
        right, bottom = px(cx + ex / 2, cy - ey / 2)
        _rectangle(picture, left, top, right, bottom, thickness=max(2, size // 160))
        if finding.kind == "equipment":
            mx, my = px(cx, cy)
            arm = max(6, size // 40)
            _rectangle(picture, mx - arm, my - 1, mx + arm, my + 1, fill=True)
            _rectangle(picture, mx - 1, my - arm, mx + 1, my + arm, fill=True)
        return encode_png(picture)


def _rectangle(picture, left, top, right, bottom, thickness=2, fill=False):
    """Draw an axis-aligned box (picture pixels, clipped) in the mark colour."""
    h, w = picture.shape[:2]
    l, r = int(max(0, math.floor(left))), int(min(w, math.ceil(right)))
    t, b = int(max(0, math.floor(top))), int(min(h, math.ceil(bottom)))
    if l >= r or t >= b:
        return
    if fill:
        picture[t:b, l:r] = _MARK
        return
    k = int(thickness)
    picture[t:min(b, t + k), l:r] = _MARK
    picture[max(t, b - k):b, l:r] = _MARK
    picture[t:b, l:min(r, l + k)] = _MARK
    picture[t:b, max(l, r - k):r] = _MARK


# -- the BCF file -------------------------------------------------------------------------------
def check_version(version):
    """ValueError unless ``version`` is one of BCF_VERSIONS."""
    if version not in BCF_VERSIONS:
        raise ValueError(f"BCF version must be one of {', '.join(BCF_VERSIONS)}, got {version!r}")


def _library(version):
    """(model module, BcfXml, TopicHandler, VisualizationInfoHandler) of a BCF version."""
    check_version(version)
    if version == "2.1":
        import bcf.v2.model as mdl
        from bcf.v2.bcfxml import BcfXml
        from bcf.v2.topic import TopicHandler
        from bcf.v2.visinfo import VisualizationInfoHandler
    else:
        import bcf.v3.model as mdl
        from bcf.v3.bcfxml import BcfXml
        from bcf.v3.topic import TopicHandler
        from bcf.v3.visinfo import VisualizationInfoHandler
    return mdl, BcfXml, TopicHandler, VisualizationInfoHandler


def storey_components(building, storey):
    """GlobalIds of what a viewpoint of ``storey`` shows: the storey's elements and spaces (the
    other storeys' are hidden, so a model without floor slabs does not show the storey below)."""
    return [e.id for e in building.elements_on(storey)] + [r.id for r in building.rooms_on(storey)]


def _components(mdl, version, selected, visible):
    """BCF Components: ``selected`` highlighted; only ``visible`` shown (DefaultVisibility false),
    spaces shown, openings not."""
    selection = mdl.ComponentSelection(component=[mdl.Component(ifc_guid=g) for g in selected]) if selected else None
    exceptions = mdl.ComponentVisibilityExceptions(component=[mdl.Component(ifc_guid=g) for g in visible])
    hints = mdl.ViewSetupHints(spaces_visible=True, space_boundaries_visible=False, openings_visible=False)
    if version == "2.1":
        return mdl.Components(view_setup_hints=hints, selection=selection,
                              visibility=mdl.ComponentVisibility(default_visibility=False, exceptions=exceptions))
    return mdl.Components(selection=selection, visibility=mdl.ComponentVisibility(
        view_setup_hints=hints, default_visibility=False, exceptions=exceptions))


def _xml_date(date):
    from xsdata.models.datatype import XmlDateTime
    date = date or _dt.datetime(1970, 1, 1, tzinfo=_dt.timezone.utc)
    if date.tzinfo is None:
        date = date.replace(tzinfo=_dt.timezone.utc)
    return XmlDateTime.from_datetime(date.astimezone(_dt.timezone.utc).replace(microsecond=0))


def build_bcf(building, version="2.1", author=DEFAULT_AUTHOR, snapshots=None, found=None):
    """The BcfXml object (of ``version``'s library) with a topic per finding of ``building``
    (``found``: its ``findings``, when the caller has them already)."""
    mdl, BcfXml, TopicHandler, VisualizationInfoHandler = _library(version)
    found = findings(building) if found is None else found
    project_id = str(uuid.uuid5(_NAMESPACE, f"{building.name}/project"))
    project_name = f"BIRS findings: {building.name or os.path.basename(building.source) or 'building'}"
    if version == "2.1":
        bcf = BcfXml.create_new(project_name)
    else:
        labels = sorted({label for f in found for label in f.labels})
        bcf = BcfXml.create_new(project_name, mdl.Extensions(
            topic_types=mdl.ExtensionsTopicTypes(topic_type=sorted(set(TOPIC_TYPES.values()))),
            topic_statuses=mdl.ExtensionsTopicStatuses(topic_status=[TOPIC_STATUS]),
            topic_labels=mdl.ExtensionsTopicLabels(topic_label=labels) if labels else None,
            users=mdl.ExtensionsUsers(user=[author])))
    bcf.project_info.project.project_id = project_id
    snapshots = snapshots or Snapshots(building)
    for finding in found:
        guid = finding_guid(building, finding)
        fields = dict(guid=guid, title=finding.title, description=finding.description, creation_author=author,
                      creation_date=_xml_date(finding.date), topic_type=TOPIC_TYPES[finding.kind],
                      topic_status=TOPIC_STATUS)
        if version == "2.1":
            topic = mdl.Topic(labels=list(finding.labels), **fields)
        else:
            topic = mdl.Topic(labels=mdl.TopicLabels(label=list(finding.labels)), **fields)
        handler = TopicHandler(topic_dir=Path(guid))
        handler.markup = mdl.Markup(topic=topic)
        width = view_width(finding)
        camera = dict(camera_view_point=mdl.Point(x=finding.center[0], y=finding.center[1],
                                                  z=finding.cut_z - CAMERA_UNDER_CUT),
                      camera_direction=mdl.Direction(x=0.0, y=0.0, z=-1.0),
                      camera_up_vector=mdl.Direction(x=0.0, y=1.0, z=0.0), view_to_world_scale=width)
        if version == "3.0":
            camera["aspect_ratio"] = 1.0
        guids = [g for g in (finding.space_guid, finding.element_guid) if g]
        visible = storey_components(building, finding.storey)
        # the direction points to the side cut away (BCF): everything above the cut
        cut = mdl.ClippingPlane(location=mdl.Point(x=finding.center[0], y=finding.center[1], z=finding.cut_z),
                                direction=mdl.Direction(x=0.0, y=0.0, z=1.0))
        info = mdl.VisualizationInfo(guid=finding_guid(building, finding, "viewpoint"),
                                     components=_components(mdl, version, guids, visible),
                                     orthogonal_camera=mdl.OrthogonalCamera(**camera),
                                     clipping_planes=mdl.VisualizationInfoClippingPlanes(clipping_plane=[cut]))
        handler.add_visinfo_handler(VisualizationInfoHandler(info, snapshot=snapshots.png(finding)),
                                    snapshot_filename="snapshot.png")
        bcf.topics[guid] = handler
    return bcf


def write_bcf(building, path, version="2.1", author=DEFAULT_AUTHOR, snapshots=None, found=None):
    """Write the BCF of ``building``'s findings (``found``, see build_bcf) to ``path``
    (atomically: a failed export leaves no file); returns the number of topics."""
    import tempfile
    bcf = build_bcf(building, version, author, snapshots, found)
    with tempfile.TemporaryDirectory(prefix="birs_bcf_") as work:
        bcf.save(os.path.join(work, "findings.bcfzip"))
        with open(os.path.join(work, "findings.bcfzip"), "rb") as f:
            write_bytes(path, f.read())
    return len(bcf.topics)
