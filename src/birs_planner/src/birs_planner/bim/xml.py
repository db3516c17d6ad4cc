"""The BIRS XML building database: read (validated against ``birs.xsd``) and atomic write.

Floats are written with ``repr`` (shortest exact round trip), so IFC -> XML -> model is
lossless. A write serialises and validates first, then writes a temporary file beside the
target, fsyncs it and ``os.replace``s it over the old one: a crash at any point leaves either
the old database or the new one, never a mix.
"""
import os
import tempfile

from lxml import etree
import numpy as np

from birs_planner.common.atomic_file import ensure_directory
from birs_planner.bim import source
from birs_planner.model.campaign import Campaign, CampaignRoom
from birs_planner.model.weights import Weights
from birs_planner.model.building import Building, BuildingError, check_model
from birs_planner.model.elements import (Door, Element, Equipment, MapChange, Mesh, Mission, Passage, Room,
                    RoomCoverage, RoomVisit, Storey, format_time, parse_time)

SCHEMA_PATH = os.path.join(os.path.dirname(os.path.abspath(__file__)), "birs.xsd")
FORMAT_VERSION = "1"
#: Attributes of <passages>: the parameters the passages were found with.
PASSAGE_PARAM_KEYS = ("min_width", "lidar_height", "resolution", "max_gap")
_schema = None


def schema():
    global _schema
    if _schema is None:
        _schema = etree.XMLSchema(etree.parse(SCHEMA_PATH))
    return _schema


def _floats(values):
    return " ".join(repr(float(v)) for v in values)


def _ints(values):
    return " ".join(str(int(v)) for v in values)


def _opt_time(text):
    return parse_time(text) if text else None


def _opt_float(text):
    return float(text) if text is not None else None


def _optional_attributes(**values):
    """repr() of the values that are not None (attributes absent = not measured)."""
    return {k: repr(float(v)) for k, v in values.items() if v is not None}


# -- model -> XML -----------------------------------------------------------------------
def to_element_tree(building, path=None):
    """The database's XML; ``path`` (where it will be written) gives the source's relative path."""
    root = etree.Element("birs", version=FORMAT_VERSION, name=building.name, schema=building.schema,
                         source=building.source or "")
    if building.source and path:
        relative = source.relative_to(building.source, path)
        if relative:
            root.set("source_relative", relative)
    if building.source_sha256:
        root.set("source_sha256", building.source_sha256)
    etree.SubElement(root, "weights", {k: repr(float(v)) for k, v in building.weights.to_dict().items()})
    storeys = etree.SubElement(root, "storeys")
    for s in building.storeys:
        etree.SubElement(storeys, "storey", id=s.id, name=s.name, elevation=repr(float(s.elevation)))
    rooms = etree.SubElement(root, "rooms")
    for r in building.rooms:
        e = etree.SubElement(rooms, "room", id=r.id, name=r.name, long_name=r.long_name, storey=r.storey,
                             center_x=repr(float(r.center[0])), center_y=repr(float(r.center[1])),
                             area_m2=repr(float(r.area_m2)), last_scan=format_time(r.last_scan),
                             hazard_level=r.hazard_level)
        etree.SubElement(e, "footprint").text = _floats(v for p in r.footprint for v in p)
        etree.SubElement(e, "walls").text = " ".join(r.wall_ids)
        if r.construction_activity:
            etree.SubElement(e, "construction_activity").text = r.construction_activity
        if r.equipment_ids:
            etree.SubElement(e, "equipment").text = " ".join(r.equipment_ids)
        if r.coverage is not None:
            e.set("coverage", repr(float(r.coverage)))
        if r.last_scan_by:
            e.set("last_scan_by", r.last_scan_by)
    doors = etree.SubElement(root, "doors")
    for d in building.doors:
        etree.SubElement(doors, "door", id=d.id, name=d.name, storey=d.storey,
                         x=repr(float(d.center[0])), y=repr(float(d.center[1])), z=repr(float(d.center[2])),
                         swing_x=repr(float(d.swing_direction[0])), swing_y=repr(float(d.swing_direction[1])),
                         operation_type=d.operation_type, width=repr(float(d.width)),
                         back_room=d.back_room, swing_room=d.swing_room)
    if building.passage_params is not None:
        passages = etree.SubElement(root, "passages", {k: repr(float(building.passage_params[k]))
                                                       for k in PASSAGE_PARAM_KEYS})
        for p in building.passages:
            etree.SubElement(passages, "passage", id=p.id, name=p.name, kind=p.kind, storey=p.storey,
                             x=repr(float(p.center[0])), y=repr(float(p.center[1])),
                             normal_x=repr(float(p.normal[0])), normal_y=repr(float(p.normal[1])),
                             width=repr(float(p.width)), depth=repr(float(p.depth)), room_a=p.room_a,
                             room_b=p.room_b, source_id=p.source_id)
    elements = etree.SubElement(root, "elements")
    for el in building.elements:
        e = etree.SubElement(elements, "element", id=el.id, name=el.name, ifc_class=el.ifc_class,
                             category=el.category, material_class=el.material_class, storey=el.storey,
                             parent_id=el.parent_id)
        for m in el.materials:
            etree.SubElement(e, "material").text = m
        if el.mesh is not None:
            mesh = etree.SubElement(e, "mesh")
            etree.SubElement(mesh, "vertices").text = _floats(el.mesh.vertices.ravel())
            etree.SubElement(mesh, "faces").text = _ints(el.mesh.faces.ravel())
    equipment = etree.SubElement(root, "equipment")
    for q in building.equipment:
        e = etree.SubElement(equipment, "item", id=q.id, name=q.name, x=repr(float(q.position[0])),
                             y=repr(float(q.position[1])), z=repr(float(q.position[2])), room_id=q.room_id,
                             covariance_xy=_floats(q.covariance_xy), n_ranges=str(int(q.n_ranges)),
                             source=q.source, quality=q.quality, stamp=format_time(q.stamp))
        if q.robots:
            e.set("robots", " ".join(q.robots))
    changes = etree.SubElement(root, "changes")
    for c in building.changes:
        e = etree.SubElement(changes, "change", id=c.id, kind=c.kind, x=repr(float(c.center[0])),
                             y=repr(float(c.center[1])), size_x=repr(float(c.size[0])),
                             size_y=repr(float(c.size[1])), room_id=c.room_id, cells=str(int(c.cells)),
                             first_seen=format_time(c.first_seen), last_seen=format_time(c.last_seen))
        if c.seen_by:
            e.set("seen_by", " ".join(c.seen_by))
    if building.missions:
        missions = etree.SubElement(root, "missions")
        for m in building.missions:
            e = etree.SubElement(missions, "mission", id=m.id, kind=m.kind, goal=m.goal, outcome=m.outcome,
                                 started=format_time(m.started), ended=format_time(m.ended),
                                 distance_m=repr(float(m.distance_m)),
                                 **_optional_attributes(position_std_mean=m.position_std_mean,
                                                        position_std_max=m.position_std_max,
                                                        error_mean=m.error_mean, error_max=m.error_max))
            if m.robot:
                e.set("robot", m.robot)
            if m.message:
                etree.SubElement(e, "message").text = m.message
            for v in m.visits:
                etree.SubElement(e, "visit", room_id=v.room_id, entered=format_time(v.entered),
                                 exited=format_time(v.exited))
            for c in m.coverage:
                etree.SubElement(e, "coverage", room_id=c.room_id, mission=repr(float(c.mission)),
                                 total=repr(float(c.total)))
    campaigns_to_xml(root, building.campaigns)
    return etree.ElementTree(root)


# -- scan campaigns (<campaigns>, birs.xsd's campaignType) --------------------------------------
def campaigns_to_xml(root, campaigns):
    """Append <campaigns> to the database's ``root`` (nothing without campaigns)."""
    if not campaigns:
        return
    parent = etree.SubElement(root, "campaigns")
    for c in campaigns:
        e = etree.SubElement(parent, "campaign", id=c.id, storey=c.storey, state=c.state,
                             older_than_days=repr(float(c.older_than_days)),
                             coverage_target=repr(float(c.coverage_target)),
                             confirm_hazard=str(bool(c.confirm_hazard)).lower(),
                             return_to_start=str(bool(c.return_to_start)).lower(),
                             max_duration=repr(float(c.max_duration)),
                             started=format_time(c.started), ended=format_time(c.ended))
        if c.robots:
            e.set("robots", " ".join(c.robots))
        if c.report:
            e.set("report", c.report)
        if c.message:
            etree.SubElement(e, "message").text = c.message
        for r in c.rooms:
            x = etree.SubElement(e, "room", room_id=r.room_id, outcome=r.outcome,
                                 viewpoints_driven=str(int(r.viewpoints_driven)),
                                 distance_m=repr(float(r.distance_m)), started=format_time(r.started),
                                 ended=format_time(r.ended),
                                 **_optional_attributes(predicted=r.predicted, coverage_before=r.coverage_before,
                                             coverage_after=r.coverage_after))
            if r.robot:
                x.set("robot", r.robot)
            if r.reason:
                etree.SubElement(x, "reason").text = r.reason
            if r.viewpoints:
                etree.SubElement(x, "viewpoints").text = _floats(v for p in r.viewpoints for v in p)


def campaigns_from_xml(root):
    """The campaigns of a validated database's ``root``."""
    parent = root.find("campaigns")
    out = []
    for e in parent if parent is not None else ():
        rooms = []
        for x in e.findall("room"):
            values = [float(v) for v in (x.findtext("viewpoints") or "").split()]
            rooms.append(CampaignRoom(
                room_id=x.get("room_id"), robot=x.get("robot", ""), outcome=x.get("outcome"),
                reason=x.findtext("reason") or "", viewpoints=list(zip(values[0::2], values[1::2])),
                predicted=_opt_float(x.get("predicted")), viewpoints_driven=int(x.get("viewpoints_driven")),
                coverage_before=_opt_float(x.get("coverage_before")),
                coverage_after=_opt_float(x.get("coverage_after")), distance_m=float(x.get("distance_m")),
                started=_opt_time(x.get("started")), ended=_opt_time(x.get("ended"))))
        out.append(Campaign(
            id=e.get("id"), storey=e.get("storey"), state=e.get("state"), message=e.findtext("message") or "",
            older_than_days=float(e.get("older_than_days")), coverage_target=float(e.get("coverage_target")),
            confirm_hazard=e.get("confirm_hazard") in ("true", "1"),
            return_to_start=e.get("return_to_start") in ("true", "1"), max_duration=float(e.get("max_duration")),
            robots=(e.get("robots") or "").split(), started=_opt_time(e.get("started")),
            ended=_opt_time(e.get("ended")), report=e.get("report", ""), rooms=rooms))
    return out


def to_bytes(building, path=None):
    tree = to_element_tree(building, path)
    if not schema().validate(tree):
        err = schema().error_log.last_error
        raise BuildingError(f"refusing to write an invalid BIRS database: {err.message}")
    return etree.tostring(tree, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def write(building, path):
    """Atomically write ``building`` to ``path`` (temp file + fsync + os.replace)."""
    path = os.path.abspath(path)
    data = to_bytes(building, path)
    directory = os.path.dirname(path)
    ensure_directory(directory)
    fd, tmp = tempfile.mkstemp(prefix=os.path.basename(path) + ".", suffix=".tmp", dir=directory)
    try:
        os.chmod(tmp, _target_mode(path))
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
        _fsync_directory(directory)  # the rename itself survives a power cut, not only a crash
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return path


def _fsync_directory(directory):
    fd = os.open(directory, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def stale_temp_files(path):
    """Temp files ``write`` left beside ``path`` when its process was killed mid-write."""
    directory, name = os.path.split(os.path.abspath(path))
    try:
        entries = os.listdir(directory)
    except OSError:
        return []
    return sorted(os.path.join(directory, e) for e in entries
                  if e.startswith(name + ".") and e.endswith(".tmp") and len(e) > len(name) + 5)


def _target_mode(path):
    """Keep an existing database's permissions; a new one gets 0666 minus the umask."""
    try:
        return os.stat(path).st_mode & 0o777
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


# -- XML -> model -----------------------------------------------------------------------
def read(path):
    """Read and validate a BIRS database; BuildingError names the file, line and problem."""
    if not os.path.isfile(path):
        raise BuildingError(f"{path}: no such file")
    if os.path.getsize(path) == 0:
        raise BuildingError(f"{path}: empty file, expected a BIRS XML database")
    try:
        tree = etree.parse(path, etree.XMLParser(resolve_entities=False, no_network=True, huge_tree=True))
    except etree.XMLSyntaxError as exc:
        raise BuildingError(f"{path}: not well-formed XML: {exc}") from None
    if tree.getroot().tag != "birs":
        raise BuildingError(f"{path}:{tree.getroot().sourceline}: root element is <{tree.getroot().tag}>, "
                            "expected <birs> (a BIRS database)")
    if not schema().validate(tree):
        err = schema().error_log.last_error
        raise BuildingError(f"{path}:{err.line}: does not match the BIRS schema: {err.message}")
    try:
        building = from_element_tree(tree)
    except ValueError as exc:
        raise BuildingError(f"{path}: {exc}") from None
    if building.source:  # its source IFC, also when both were moved (bim.source)
        building.source_candidates = source.candidates(building.source, tree.getroot().get("source_relative", ""), path)
        building.source = source.best_guess(building.source_candidates)
    else:  # not made from an IFC: it names itself
        building.source = os.path.abspath(path)
    _check_references(building, path)
    check_model(building, path)
    return building


def from_element_tree(tree):
    root = tree.getroot()
    w = root.find("weights")
    weights = Weights.from_dict({k: float(v) for k, v in w.attrib.items()})
    b = Building(name=root.get("name"), source=root.get("source", ""), schema=root.get("schema"),
                 weights=weights, source_sha256=root.get("source_sha256", ""))
    for s in root.find("storeys"):
        b.storeys.append(Storey(id=s.get("id"), name=s.get("name"), elevation=float(s.get("elevation"))))
    for e in root.find("rooms"):
        coords = [float(v) for v in (e.findtext("footprint") or "").split()]
        if len(coords) % 2:
            raise ValueError(f"line {e.sourceline}: room {e.get('id')}: footprint has an odd number of values")
        b.rooms.append(Room(
            id=e.get("id"), name=e.get("name"), long_name=e.get("long_name", ""), storey=e.get("storey", ""),
            footprint=list(zip(coords[0::2], coords[1::2])),
            center=(float(e.get("center_x")), float(e.get("center_y"))), area_m2=float(e.get("area_m2")),
            wall_ids=(e.findtext("walls") or "").split(), last_scan=_opt_time(e.get("last_scan")),
            last_scan_by=e.get("last_scan_by", ""), hazard_level=e.get("hazard_level"),
            construction_activity=e.findtext("construction_activity") or "",
            equipment_ids=(e.findtext("equipment") or "").split(), coverage=_opt_float(e.get("coverage"))))
    for e in root.find("doors"):
        b.doors.append(Door(
            id=e.get("id"), name=e.get("name"), storey=e.get("storey", ""),
            center=(float(e.get("x")), float(e.get("y")), float(e.get("z"))),
            swing_direction=(float(e.get("swing_x")), float(e.get("swing_y"))),
            operation_type=e.get("operation_type"), width=float(e.get("width")),
            back_room=e.get("back_room"), swing_room=e.get("swing_room")))
    passages = root.find("passages")
    if passages is not None:
        b.passage_params = {k: float(passages.get(k)) for k in PASSAGE_PARAM_KEYS}
        for e in passages:
            b.passages.append(Passage(
                id=e.get("id"), name=e.get("name"), kind=e.get("kind"), storey=e.get("storey", ""),
                center=(float(e.get("x")), float(e.get("y"))),
                normal=(float(e.get("normal_x")), float(e.get("normal_y"))), width=float(e.get("width")),
                depth=float(e.get("depth")), room_a=e.get("room_a"), room_b=e.get("room_b"),
                source_id=e.get("source_id", "")))
    for e in root.find("elements"):
        mesh = None
        m = e.find("mesh")
        if m is not None:
            verts = np.array((m.findtext("vertices") or "").split(), dtype=np.float64)
            faces = np.array((m.findtext("faces") or "").split(), dtype=np.int64)
            if verts.size % 3 or faces.size % 3 or (faces.size and faces.max() >= verts.size // 3):
                raise ValueError(f"line {m.sourceline}: element {e.get('id')}: malformed mesh")
            mesh = Mesh(verts, faces)
        b.elements.append(Element(
            id=e.get("id"), name=e.get("name"), ifc_class=e.get("ifc_class"), category=e.get("category"),
            material_class=e.get("material_class"), materials=[x.text or "" for x in e.findall("material")],
            storey=e.get("storey", ""), parent_id=e.get("parent_id", ""), mesh=mesh))
    for e in root.find("equipment"):
        cov = tuple(float(v) for v in e.get("covariance_xy").split())
        if len(cov) != 4:
            raise ValueError(f"line {e.sourceline}: equipment {e.get('id')}: covariance_xy needs 4 values")
        b.equipment.append(Equipment(
            id=e.get("id"), name=e.get("name"),
            position=(float(e.get("x")), float(e.get("y")), float(e.get("z"))), room_id=e.get("room_id"),
            covariance_xy=cov, n_ranges=int(e.get("n_ranges")), source=e.get("source"),
            stamp=_opt_time(e.get("stamp")), robots=(e.get("robots") or "").split()))
    for e in root.find("changes"):
        b.changes.append(MapChange(
            id=e.get("id"), kind=e.get("kind"), center=(float(e.get("x")), float(e.get("y"))),
            size=(float(e.get("size_x")), float(e.get("size_y"))), room_id=e.get("room_id"),
            cells=int(e.get("cells")), first_seen=_opt_time(e.get("first_seen")),
            last_seen=_opt_time(e.get("last_seen")), seen_by=(e.get("seen_by") or "").split()))
    for e in root.find("missions") if root.find("missions") is not None else ():
        b.missions.append(Mission(
            id=e.get("id"), kind=e.get("kind"), goal=e.get("goal"), outcome=e.get("outcome"),
            message=e.findtext("message") or "", robot=e.get("robot", ""), started=_opt_time(e.get("started")),
            ended=_opt_time(e.get("ended")), distance_m=float(e.get("distance_m")),
            visits=[RoomVisit(v.get("room_id"), _opt_time(v.get("entered")), _opt_time(v.get("exited")))
                    for v in e.findall("visit")],
            coverage=[RoomCoverage(c.get("room_id"), float(c.get("mission")), float(c.get("total")))
                      for c in e.findall("coverage")],
            **{k: _opt_float(e.get(k)) for k in ("position_std_mean", "position_std_max", "error_mean",
                                                  "error_max")}))
    b.campaigns = campaigns_from_xml(root)
    return b


def _check_references(building, path):
    """Cross references the XSD cannot express: doors join known rooms, walls exist."""
    from birs_planner.model.elements import OUTSIDE
    room_ids = {r.id for r in building.rooms}
    element_ids = {e.id for e in building.elements}
    for d in building.doors:
        for side in d.rooms:
            if side and side != OUTSIDE and side not in room_ids:
                raise BuildingError(f"{path}: door {d.name} ({d.id}) joins unknown room {side!r}")
    for p in building.passages:
        for side in p.rooms:
            if side not in room_ids:
                raise BuildingError(f"{path}: passage {p.name} ({p.id}) joins unknown room {side!r}")
    for c in building.campaigns:
        for r in c.rooms:
            if r.room_id not in room_ids:
                raise BuildingError(f"{path}: campaign {c.id} visits unknown room {r.room_id!r}")
    for r in building.rooms:
        missing = [w for w in r.wall_ids if w not in element_ids]
        if missing:
            raise BuildingError(f"{path}: room {r.name} ({r.id}) lists unknown wall(s) {', '.join(missing)}")
