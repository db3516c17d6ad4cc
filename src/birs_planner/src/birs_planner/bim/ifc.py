"""Read the building model from an IFC file (IFC2X3, IFC4, IFC4X3) with ifcopenshell.

What becomes what:

* every ``IfcSpace`` -> a :class:`Room` (footprint = union of its triangulated body projected
  on the floor; centre = centroid, or a point inside when the centroid falls outside; area
  from a quantity set's NetFloorArea/GrossFloorArea, else the footprint);
* every ``IfcDoor`` -> a :class:`Door` (centre of its body; swing direction = +Y axis of its
  ObjectPlacement in world coordinates; OperationType from the door, else its type/style);
* walls, curtain walls, plates, members, windows, doors, columns, furniture, proxies
  -> :class:`Element` with material names, a material class and the world-space mesh.
  ``IfcCurtainWall``, and walls/plates whose material name contains glass/glazing,
  count as curtain walls.

Which rooms a door joins: the spaces that name the door in ``IfcRelSpaceBoundary``; where
that gives fewer than two, the rooms containing a point a short step either side of the door
along its Y axis. The +Y side is the room the door swings into. A side with no room is
:data:`OUTSIDE`; the planner only routes through "outside" when no indoor route exists.

Which walls bound a room: ``IfcRelSpaceBoundary`` where the model has any for that room, else
geometry (the wall's footprint runs along the room's outline for at least 0.5 m).

Door-less passages (:mod:`birs_planner.bim.passages` decides on the BIM grid): an
``IfcOpeningElement`` voiding a wall and filled by nothing, with a room either side of the
wall; a virtual space boundary (an ``IfcVirtualElement``, or an ``IfcRelSpaceBoundary`` marked
VIRTUAL) that stands across the lidar plane, between the spaces it bounds; and, found from the
geometry alone, footprints of one storey that share a stretch free at lidar height.

Site knowledge from ``Pset_BIRS`` on IfcSpace: ``LastScanDate`` (ISO date), ``HazardLevel``
(none/low/high), ``ConstructionActivity`` (text), ``ScanCoverage`` (0-1, what an as-found IFC
carries). Missing means never scanned / no hazard / not measured.
"""
import math
import multiprocessing
import os
import re
import threading

import numpy as np

from birs_planner.model.building import (OUTSIDE, Building, BuildingError, Door, Element, Mesh, Room, Storey, check_model, on_storey,
                    parse_time, polygon_area, unit)

SUPPORTED_SCHEMAS = ("IFC2X3", "IFC4", "IFC4X1", "IFC4X2", "IFC4X3")

#: IFC classes kept as physical elements (subtypes included), with their category.
ELEMENT_CLASSES = (
    ("IfcCurtainWall", "curtain_wall"),
    ("IfcWall", "wall"),
    ("IfcPlate", "other"),
    ("IfcMember", "other"),
    ("IfcWindow", "window"),
    ("IfcDoor", "door"),
    ("IfcColumn", "column"),
    ("IfcFurnishingElement", "furniture"),
    ("IfcBuildingElementProxy", "other"),
    ("IfcRailing", "other"),
    ("IfcStair", "other"),
    ("IfcStairFlight", "other"),
    ("IfcRamp", "other"),
    ("IfcRampFlight", "other"),
)

# Word starts only: "Fiberglass Batt" is insulation, not a glass wall.
_GLASS = re.compile(r"\b(glass|glaz|verre|vitr|glas\b)", re.IGNORECASE)
_CONCRETE = re.compile(r"concrete|b[eé]ton|masonry|ma[cç]onnerie|brick|block|cmu|stone|ziegel|mauer|"
                       r"kalksand|porenbeton|leichtbeton|stahlbeton|cement", re.IGNORECASE)
_DRYWALL = re.compile(r"gypsum|drywall|plaster|gyp|gips|placo|stud|partition|metal stud", re.IGNORECASE)

#: ifcopenshell geometry kernel of the import.
GEOMETRY_LIBRARY = "hybrid-cgal-simple-opencascade"
#: Steps (m) tried either side of a door along its Y axis to find the room there.
DOOR_PROBE_STEPS = (0.3, 0.5, 0.8, 1.2)
#: A wall bounds a room when its footprint (grown by this tolerance, m) covers at least
#: WALL_CONTACT_MIN_M of the room's outline.
WALL_CONTACT_TOL_M = 0.15
WALL_CONTACT_MIN_M = 0.5


def material_class_of(category, materials):
    """Material class for the BIM grid from the element category and its material names."""
    if category in ("curtain_wall", "window"):
        return "glass"
    if category == "door":
        return "door"
    if category == "furniture":
        return "furniture"
    text = " ".join(materials)
    if _GLASS.search(text):
        return "glass"
    if _CONCRETE.search(text):
        return "concrete"
    if _DRYWALL.search(text):
        return "drywall"
    return "other"


# -- file checks -------------------------------------------------------------------------
_VALID_ESCAPE = re.compile(r"\\\\|\\X\\[0-9A-Fa-f]{2}|\\X[024]\\|\\S\\.|\\P[A-I]?\\|\\")


def _repair_escapes(text):
    """Double lone backslashes inside STEP strings (some exporters write them raw)."""
    count = 0

    def fix(m):
        nonlocal count
        if m.group(0) == "\\":
            count += 1
            return "\\\\"
        return m.group(0)
    return _VALID_ESCAPE.sub(fix, text), count


def _check_step_file(path):
    """Cheap checks with precise messages before handing the file to ifcopenshell."""
    if not os.path.exists(path):
        raise BuildingError(f"{path}: no such file")
    if os.path.isdir(path):
        raise BuildingError(f"{path}: is a directory, expected an IFC file")
    size = os.path.getsize(path)
    if size == 0:
        raise BuildingError(f"{path}: empty file, expected an IFC (ISO-10303-21) file")
    with open(path, "rb") as f:
        head = f.read(4096)
        f.seek(max(0, size - 4096))
        tail = f.read()
    if not head.lstrip(b"\xef\xbb\xbf \t\r\n").startswith(b"ISO-10303-21;"):
        raise BuildingError(f"{path}: not an IFC file (no ISO-10303-21 header; IFC-XML and IFC-ZIP "
                            "are not supported)")
    if b"END-ISO-10303-21;" not in tail:
        raise BuildingError(f"{path}: truncated IFC file (no END-ISO-10303-21; trailer)")
    m = re.search(rb"FILE_SCHEMA\s*\(\s*\(\s*'([^']*)'", head)
    if not m:
        raise BuildingError(f"{path}: malformed IFC header (no FILE_SCHEMA)")
    schema = m.group(1).decode("ascii", "replace").upper()
    if not schema.startswith(SUPPORTED_SCHEMAS):
        raise BuildingError(f"{path}: unsupported schema {schema!r} (supported: IFC2X3, IFC4, IFC4X3)")
    return schema


def open_ifc(path):
    """Open with ifcopenshell; returns (file, warnings). BuildingError on any failure.

    ifcopenshell skips entities it cannot parse and only logs them, so a file whose parse
    logged errors is rejected here rather than imported with pieces missing.
    """
    import ifcopenshell
    _check_step_file(path)
    warnings = []
    model, errors = _quiet_open(ifcopenshell.open, path)
    if model is None and any("Unexpected" in e or "Syntax" in e for e in errors):
        # Second chance for a known exporter defect: raw backslashes inside strings.
        with open(path, "r", encoding="utf-8", errors="surrogateescape") as f:
            text, fixed = _repair_escapes(f.read())
        if fixed:
            repaired, repaired_errors = _quiet_open(ifcopenshell.file.from_string, text)
            if repaired is not None and not repaired_errors:
                warnings.append(f"{path}: repaired {fixed} invalid backslash escape(s) in strings")
                return repaired, warnings
    if errors:
        more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
        raise BuildingError(f"{path}: malformed IFC file: {_with_line(path, errors[0])}{more}")
    return model, warnings


def _quiet_open(opener, arg):
    """(model or None, [error lines from ifcopenshell's log]).

    A failed ifcopenshell.file leaves a half-built object whose destructor prints a
    traceback; it is collected here with that silenced.
    """
    import gc
    import sys
    import ifcopenshell
    ifcopenshell.get_log()  # reading the log empties it
    hook = sys.unraisablehook
    sys.unraisablehook = lambda *_: None
    try:
        try:
            model, failure = opener(arg), None
        except Exception as exc:  # ifcopenshell raises its own Error/RuntimeError types
            model, failure = None, str(exc) or type(exc).__name__
        gc.collect()
    finally:
        sys.unraisablehook = hook
    errors = [re.sub(r"^\[Error\] \[[^\]]*\] ", "", ln).strip()
              for ln in ifcopenshell.get_log().splitlines() if "[Error]" in ln]
    if model is None and not errors:
        errors = [failure]
    return model, errors


def _with_line(path, message):
    """Turn ifcopenshell's 'at offset N' into 'line L' for people."""
    m = re.search(r"at offset (\d+)", message)
    if not m:
        return message
    try:
        with open(path, "rb") as f:
            line = f.read(int(m.group(1))).count(b"\n") + 1
    except OSError:
        return message
    return f"line {line}: " + message[:m.start()].rstrip()


# -- geometry ------------------------------------------------------------------------------
def _triangulate(model, products, threads=None, progress=None):
    """GlobalId -> Mesh in world coordinates (metres), openings subtracted."""
    import ifcopenshell.geom
    settings = ifcopenshell.geom.settings()
    settings.set("use-world-coords", True)
    meshes = {}
    if not products:
        return meshes
    threads = threads or max(1, min(4, multiprocessing.cpu_count()))
    # CGAL's simple kernel first (2-3x faster on the extrusions and openings buildings are made
    # of), Open CASCADE for what it cannot do; the grids come out the same (tests/test_bim_ifc.py)
    iterator = ifcopenshell.geom.iterator(settings, model, threads, include=products,
                                          geometry_library=GEOMETRY_LIBRARY)
    total = len(products)
    if not iterator.initialize():
        return meshes
    done = 0
    while True:
        shape = iterator.get()
        verts = np.asarray(shape.geometry.verts, dtype=np.float64)
        faces = np.asarray(shape.geometry.faces, dtype=np.int64)
        if verts.size and faces.size:
            meshes[shape.guid] = Mesh(verts, faces)
        done += 1
        if progress and (done % 200 == 0):
            progress(f"triangulated {done}/{total} products")
        if not iterator.next():
            break
    return meshes


def _footprint(mesh):
    """Union of the mesh triangles projected on XY (shapely Polygon/MultiPolygon or None)."""
    from shapely.geometry import Polygon
    from shapely.ops import unary_union
    tris = mesh.triangles()[:, :, :2]
    a = tris[:, 1] - tris[:, 0]
    b = tris[:, 2] - tris[:, 0]
    area = 0.5 * np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
    tris = tris[area > 1e-6]
    if not len(tris):
        return None
    shape = unary_union([Polygon(t) for t in tris]).buffer(0)
    return None if shape.is_empty else shape


def _largest_polygon(shape):
    if shape is None:
        return None
    if shape.geom_type == "Polygon":
        return shape
    polys = [g for g in getattr(shape, "geoms", []) if g.geom_type == "Polygon"]
    return max(polys, key=lambda p: p.area) if polys else None


# -- attribute helpers -------------------------------------------------------------------------
def _storey_of(product, cache):
    """The IfcBuildingStorey above a product through containment/aggregation/nesting."""
    import ifcopenshell.util.element as ue
    key = product.id()
    if key in cache:
        return cache[key]
    result = None
    node, seen = product, set()
    while node is not None and node.id() not in seen:
        seen.add(node.id())
        if node.is_a("IfcBuildingStorey"):
            result = node
            break
        parent = ue.get_container(node) or ue.get_aggregate(node) or ue.get_nest(node)
        if parent is None and node.is_a("IfcOpeningElement"):
            voids = getattr(node, "VoidsElements", None)
            parent = voids[0].RelatingBuildingElement if voids else None
        node = parent
    cache[key] = result
    return result


def _materials(element):
    import ifcopenshell.util.element as ue
    try:
        mats = ue.get_materials(element, should_inherit=True)
    except Exception:
        mats = []
    names = []
    for m in mats:
        name = (getattr(m, "Name", None) or getattr(m, "Category", None) or "").strip()
        if name and name not in names:
            names.append(name)
    return names


def _door_operation(door):
    import ifcopenshell.util.element as ue
    op = getattr(door, "OperationType", None)
    if op and op not in ("NOTDEFINED", "USERDEFINED"):
        return op
    door_type = ue.get_type(door)
    type_op = getattr(door_type, "OperationType", None) if door_type is not None else None
    return type_op or op or "NOTDEFINED"


def _placement_matrix(product, scale):
    import ifcopenshell.util.placement as up
    if product.ObjectPlacement is None:
        return None
    m = np.array(up.get_local_placement(product.ObjectPlacement), dtype=float)
    m[:3, 3] *= scale
    return m


def _pset_birs(space, path, label):
    """Pset_BIRS -> (last_scan, hazard, activity, coverage), with entity-specific errors."""
    import ifcopenshell.util.element as ue
    props = ue.get_pset(space, "Pset_BIRS") or {}
    last_scan = None
    raw = props.get("LastScanDate")
    if raw not in (None, ""):
        try:
            last_scan = parse_time(raw, "LastScanDate")
        except ValueError:
            raise BuildingError(f"{path}: {label}: Pset_BIRS.LastScanDate: expected an ISO date "
                                f"(YYYY-MM-DD), got {raw!r}") from None
    hazard = str(props.get("HazardLevel") or "none").strip().lower()
    if hazard not in ("none", "low", "high"):
        raise BuildingError(f"{path}: {label}: Pset_BIRS.HazardLevel: expected none, low or high, "
                            f"got {props.get('HazardLevel')!r}")
    activity = str(props.get("ConstructionActivity") or "").strip()
    coverage = props.get("ScanCoverage")
    if coverage is not None:
        try:
            coverage = float(coverage)
        except (TypeError, ValueError):
            coverage = math.nan
        if not 0.0 <= coverage <= 1.0:
            raise BuildingError(f"{path}: {label}: Pset_BIRS.ScanCoverage: expected a fraction in [0, 1], "
                                f"got {props.get('ScanCoverage')!r}")
    return last_scan, hazard, activity, coverage


def _space_area(space, area_scale):
    import ifcopenshell.util.element as ue
    qtos = ue.get_psets(space, qtos_only=True) or {}
    for key in ("NetFloorArea", "GrossFloorArea"):
        for props in qtos.values():
            value = props.get(key)
            if isinstance(value, (int, float)) and value > 0:
                return float(value) * area_scale
    return None


# -- the reader ----------------------------------------------------------------------------------
#: The entity being read, for the message when a malformed one breaks the reader.
_CURRENT = threading.local()


def _reading(entities):
    """``entities``, each noted as the one being read while the loop body runs."""
    for entity in entities:
        _CURRENT.entity = entity
        yield entity


def _entity_line(path, entity_id):
    """Line number of ``#id=`` in the file (only computed for an error message)."""
    pattern = re.compile(rb"^\s*#%d\s*=" % entity_id)
    try:
        with open(path, "rb") as f:
            for number, line in enumerate(f, 1):
                if pattern.match(line):
                    return number
    except OSError:
        pass
    return None


def _describe_current(path):
    entity = getattr(_CURRENT, "entity", None)
    if entity is None:
        return "the model"
    try:
        entity_id, ifc_class = entity.id(), entity.is_a()
    except Exception:
        return "an entity"
    line = _entity_line(path, entity_id)
    return (f"line {line}: " if line else "") + f"#{entity_id} {ifc_class} (or an entity it references)"


def read(path, threads=None, progress=None, passage_params=None, cache_dir=None):
    """IFC file -> :class:`Building`. Raises BuildingError with a one-line message.

    ``passage_params`` (:class:`birs_planner.bim.passages.PassageParams`) says how door-less
    passages are found; default: a Jackal's width plus clearance, the lidar at 0.3 m.
    ``cache_dir``: where the grids rasterised to find them are kept (see ``grid.rasterize``).

    ifcopenshell parses attribute values as the file writes them, not as the schema types
    them, so a malformed entity (a text where a reference belongs, a reference to the wrong
    class) breaks whatever reads it; that becomes a BuildingError naming the entity."""
    path = str(path)
    _CURRENT.entity = None
    try:
        building = _read(path, threads, progress, passage_params, cache_dir)
    except BuildingError:
        raise
    except Exception as exc:
        raise BuildingError(f"{path}: {_describe_current(path)}: not as the IFC schema defines it "
                            f"({type(exc).__name__}: {str(exc)[:200]})") from None
    finally:
        _CURRENT.entity = None
    check_model(building, path)
    return building


def _read(path, threads, progress, passage_params, cache_dir):
    import ifcopenshell.util.unit as uu
    model, warnings = open_ifc(path)
    spaces = model.by_type("IfcSpace")
    if not spaces:
        raise BuildingError(f"{path}: no IfcSpace in the model: BIRS needs spaces (rooms) to plan")
    scale = uu.calculate_unit_scale(model)
    try:
        area_scale = uu.calculate_unit_scale(model, "AREAUNIT")
    except Exception:
        area_scale = scale * scale

    projects = model.by_type("IfcBuilding") or model.by_type("IfcProject")
    name = (projects[0].Name or projects[0].LongName or "") if projects else ""
    building = Building(name=name or os.path.splitext(os.path.basename(path))[0],
                        source=os.path.abspath(path), schema=model.schema)
    building.warnings.extend(warnings)

    storey_cache = {}
    for s in _reading(model.by_type("IfcBuildingStorey")):
        building.storeys.append(Storey(id=s.GlobalId, name=s.Name or s.LongName or s.GlobalId,
                                       elevation=float(s.Elevation or 0.0) * scale))
    storey_name = {s.id: s.name for s in building.storeys}

    def storey_of(product):
        s = _storey_of(product, storey_cache)
        return storey_name.get(s.GlobalId, "") if s is not None else ""

    element_products = []
    seen = set()
    for ifc_class, category in ELEMENT_CLASSES:
        try:
            found = model.by_type(ifc_class)
        except RuntimeError:  # class not in this schema
            continue
        for p in found:
            if p.id() not in seen:
                seen.add(p.id())
                if not _birs_finding(p):  # what an as-found IFC adds is site knowledge, not a building element
                    element_products.append((p, category))
    meshes = _triangulate(model, list(spaces) + [p for p, _ in element_products], threads, progress)

    # Elements ------------------------------------------------------------------------------
    import ifcopenshell.util.element as ue
    for product, category in element_products:
        _CURRENT.entity = product
        materials = _materials(product)
        parent = ue.get_aggregate(product)
        parent_id = parent.GlobalId if parent is not None and parent.is_a("IfcElement") else ""
        if product.is_a("IfcPlate") or product.is_a("IfcWall"):
            in_curtain_wall = parent is not None and parent.is_a("IfcCurtainWall")
            if _GLASS.search(" ".join(materials)) or (product.is_a("IfcPlate") and in_curtain_wall):
                category = "curtain_wall"
        building.elements.append(Element(
            id=product.GlobalId, name=product.Name or "", ifc_class=product.is_a(), category=category,
            material_class=material_class_of(category, materials), materials=materials,
            storey=storey_of(product), parent_id=parent_id, mesh=meshes.get(product.GlobalId)))

    # Rooms -----------------------------------------------------------------------------------
    room_shapes = {}
    for space in _reading(spaces):
        label = f"IfcSpace #{space.id()} {space.Name or space.LongName or ''}".rstrip()
        mesh = meshes.get(space.GlobalId)
        poly = _largest_polygon(_footprint(mesh)) if mesh is not None else None
        if poly is None:
            building.warnings.append(f"{path}: {label}: no usable geometry, skipped")
            continue
        poly = poly.simplify(0.005)
        ring = list(poly.exterior.coords)[:-1]
        if polygon_area(ring) < 0:
            ring.reverse()
        centroid = poly.centroid
        center = centroid if poly.contains(centroid) else poly.representative_point()
        last_scan, hazard, activity, coverage = _pset_birs(space, path, label)
        area = _space_area(space, area_scale)
        room = Room(id=space.GlobalId, name=space.Name or space.LongName or f"space-{space.id()}",
                    long_name=space.LongName or "", storey=storey_of(space),
                    footprint=[(float(x), float(y)) for x, y in ring],
                    center=(float(center.x), float(center.y)),
                    area_m2=float(area if area is not None else poly.area),
                    last_scan=last_scan, hazard_level=hazard, construction_activity=activity,
                    coverage=coverage)
        building.rooms.append(room)
        room_shapes[room.id] = poly
    if not building.rooms:
        raise BuildingError(f"{path}: none of the {len(spaces)} IfcSpace has usable geometry")

    boundaries = _space_boundaries(model, set(room_shapes))
    _assign_walls(building, boundaries, room_shapes)
    finder = _RoomFinder(building, room_shapes)
    _read_doors(building, model, scale, meshes, boundaries, finder, storey_of)

    # Door-less passages -----------------------------------------------------------------------
    from birs_planner.bim.passages import PassageParams, find_passages
    params = passage_params or PassageParams()
    stretches = (_opening_stretches(model, building, finder, storey_of, params.resolution)
                 + _virtual_stretches(model, building, finder, params, scale))
    building.passages = find_passages(building, stretches, params, progress, cache_dir)
    building.passage_params = params.to_dict()
    _read_findings(building, model, path, scale, storey_of)
    return building


#: property sets of what birs_export's as-found IFC adds (birs_planner.bim.as_found)
FINDING_PSETS = ("Pset_BIRS", "Pset_BIRS_Change")


def _birs_finding(product):
    """The as-found property set of ``product`` ("Pset_BIRS" with a UwbId: a located item;
    "Pset_BIRS_Change": a map change) as (name, properties), or None."""
    import ifcopenshell.util.element as ue
    if not product.is_a("IfcBuildingElementProxy"):
        return None
    change = ue.get_pset(product, "Pset_BIRS_Change")
    if change:
        return "Pset_BIRS_Change", change
    item = ue.get_pset(product, "Pset_BIRS")
    return ("Pset_BIRS", item) if item and item.get("UwbId") else None


def _referencing_space(product):
    for rel in getattr(product, "ReferencedInStructures", None) or ():
        if rel.RelatingStructure is not None and rel.RelatingStructure.is_a("IfcSpace"):
            return rel.RelatingStructure.GlobalId
    return ""


def _read_findings(building, model, path, scale, storey_of):
    """Equipment items and map changes an as-found IFC holds (see birs_planner.bim.as_found)."""
    from birs_planner.model.building import Equipment, MapChange

    def number(props, key, label, default=0.0):
        value = props.get(key, default)
        if not isinstance(value, (int, float)) or not np.isfinite(value):
            raise BuildingError(f"{path}: {label}: {key}: expected a number, got {value!r}")
        return float(value)

    def time(props, key, label):
        raw = props.get(key)
        if raw in (None, ""):
            return None
        try:
            return parse_time(raw, key)
        except ValueError:
            raise BuildingError(f"{path}: {label}: {key}: expected an ISO date and time, got {raw!r}") from None
    for product in model.by_type("IfcBuildingElementProxy"):
        found = _birs_finding(product)
        if found is None:
            continue
        _CURRENT.entity = product
        pset, props = found
        label = f"IfcBuildingElementProxy #{product.id()} {product.Name or ''}".rstrip() + f" {pset}"
        matrix = _placement_matrix(product, scale)
        x, y, z = (matrix[:3, 3] if matrix is not None else (0.0, 0.0, 0.0))
        level = building.storey(storey_of(product)) if storey_of(product) else None
        floor = level.elevation if level is not None else 0.0
        if pset == "Pset_BIRS_Change":
            kind = str(props.get("Kind") or "")
            if kind not in ("new_obstacle", "missing_element"):
                raise BuildingError(f"{path}: {label}: Kind: expected new_obstacle or missing_element, got {kind!r}")
            building.changes.append(MapChange(
                id=str(props.get("ChangeId") or product.GlobalId), kind=kind, center=(float(x), float(y)),
                size=(number(props, "SizeX", label), number(props, "SizeY", label)),
                room_id=_referencing_space(product), cells=int(number(props, "Cells", label)),
                first_seen=time(props, "DetectedAt", label), last_seen=time(props, "LastSeenAt", label)))
        else:
            covariance = str(props.get("CovarianceXY") or "").split()
            try:
                covariance = tuple(float(v) for v in covariance) if covariance else (0.0, 0.0, 0.0, 0.0)
            except ValueError:
                covariance = ()
            if len(covariance) != 4:
                raise BuildingError(f"{path}: {label}: CovarianceXY: expected 4 numbers, got {props.get('CovarianceXY')!r}")
            building.equipment.append(Equipment(
                id=str(props["UwbId"]), name=str(props["Name"] if "Name" in props else product.Name or ""),
                position=(float(x), float(y), number(props, "HeightAboveFloor", label, float(z) - floor)),
                room_id=_referencing_space(product), covariance_xy=covariance,
                n_ranges=int(number(props, "RangeCount", label)), source=str(props.get("PositionSource") or "ifc"),
                stamp=time(props, "EstimatedAt", label)))
    _CURRENT.entity = None


def _space_boundaries(model, room_ids):
    """element GlobalId -> set of room ids, and room id -> set of element ids, from IfcRelSpaceBoundary."""
    by_element, by_room = {}, {}
    for rel in _reading(model.by_type("IfcRelSpaceBoundary")):
        space, element = rel.RelatingSpace, rel.RelatedBuildingElement
        if space is None or element is None or not space.is_a("IfcSpace") or space.GlobalId not in room_ids:
            continue
        by_element.setdefault(element.GlobalId, set()).add(space.GlobalId)
        by_room.setdefault(space.GlobalId, set()).add(element.GlobalId)
    return by_element, by_room


def _assign_walls(building, boundaries, room_shapes):
    from shapely.strtree import STRtree
    _, by_room = boundaries
    walls = [e for e in building.elements if e.category in ("wall", "curtain_wall")]
    wall_ids = {w.id for w in walls}
    # A curtain wall's plates stand for it: report the IfcCurtainWall, not each plate.
    owner = {w.id: (w.parent_id if w.parent_id in wall_ids and w.ifc_class != "IfcCurtainWall" else w.id)
             for w in walls}
    shapes, shape_owner = [], []
    for w in walls:
        fp = _footprint(w.mesh) if w.mesh is not None else None
        if fp is not None:
            shapes.append(fp.buffer(WALL_CONTACT_TOL_M))
            shape_owner.append(w)
    tree = STRtree(shapes) if shapes else None
    for room in building.rooms:
        found = []
        if room.id in by_room:
            found = [owner[e] for e in by_room[room.id] if e in owner]
        elif tree is not None:
            outline = room_shapes[room.id].exterior
            for i in tree.query(room_shapes[room.id].buffer(WALL_CONTACT_TOL_M)):
                wall = shape_owner[int(i)]
                if wall.storey and room.storey and wall.storey != room.storey:
                    continue
                if outline.intersection(shapes[int(i)]).length >= WALL_CONTACT_MIN_M:
                    found.append(owner[wall.id])
        room.wall_ids = sorted(set(found), key=[w.id for w in walls].index)


class _RoomFinder:
    """Which room of a storey lies at a point, or a short step either side of one."""

    def __init__(self, building, room_shapes):
        from shapely.strtree import STRtree
        self.rooms = {r.id: r for r in building.rooms}
        self.ids = list(room_shapes)
        self.shapes = [room_shapes[i] for i in self.ids]
        self.tree = STRtree(self.shapes)

    def at(self, x, y, storey):
        """Smallest room covering (x, y) on ``storey`` (rooms or storey unknown match), or ""."""
        from shapely.geometry import Point
        pt = Point(x, y)
        hits = [self.ids[int(i)] for i in self.tree.query(pt) if self.shapes[int(i)].covers(pt)]
        hits = [rid for rid in hits if on_storey(self.rooms[rid].storey, storey)]
        return min(hits, key=lambda rid: self.rooms[rid].area_m2) if hits else ""

    def probe(self, cx, cy, dx, dy, storey, offset=0.0):
        """The first room found stepping DOOR_PROBE_STEPS beyond ``offset`` along (dx, dy)."""
        for step in DOOR_PROBE_STEPS:
            rid = self.at(cx + (offset + step) * dx, cy + (offset + step) * dy, storey)
            if rid:
                return rid
        return ""


def _read_doors(building, model, scale, meshes, boundaries, finder, storey_of):
    by_element, _ = boundaries
    rooms = finder.rooms
    for door in _reading(model.by_type("IfcDoor")):
        mesh = meshes.get(door.GlobalId)
        placement = _placement_matrix(door, scale)
        if mesh is not None:
            x0, y0, x1, y1 = mesh.bounds_xy()
            center = (0.5 * (x0 + x1), 0.5 * (y0 + y1), mesh.z_range[0])
        elif placement is not None:
            center = tuple(float(v) for v in placement[:3, 3])
        else:
            building.warnings.append(f"door #{door.id()} {door.Name or ''}: no placement or geometry, skipped")
            continue
        swing = (0.0, 1.0)
        if placement is not None:
            try:
                swing = unit(placement[0, 1], placement[1, 1])
            except ValueError:
                building.warnings.append(f"door #{door.id()} {door.Name or ''}: vertical Y axis, swing unknown")
        storey = storey_of(door)
        cx, cy = center[0], center[1]
        plus = finder.probe(cx, cy, swing[0], swing[1], storey)
        minus = finder.probe(cx, cy, -swing[0], -swing[1], storey)
        listed = sorted(by_element.get(door.GlobalId, ()))
        if len(listed) > 2 and plus in listed and minus in listed and plus != minus:
            # a door listed by more than two spaces (a leaf in a corner): probing says which two
            swing_room, back_room = plus, minus
        elif len(listed) >= 2:
            # Boundaries are authoritative for *which* rooms; geometry decides the side.
            pair = listed[:2]
            if plus in pair:
                swing_room, back_room = plus, pair[1 - pair.index(plus)]
            elif minus in pair:
                back_room, swing_room = minus, pair[1 - pair.index(minus)]
            else:
                def along(rid):
                    rx, ry = rooms[rid].center
                    return (rx - cx) * swing[0] + (ry - cy) * swing[1]
                back_room, swing_room = sorted(pair, key=along)
        else:
            swing_room, back_room = plus, minus
            if len(listed) == 1 and listed[0] not in (plus, minus):
                # trust the boundary for the room we could not find by probing
                if not swing_room:
                    swing_room = listed[0]
                elif not back_room:
                    back_room = listed[0]
        if swing_room or back_room:
            swing_room = swing_room or OUTSIDE
            back_room = back_room or OUTSIDE
        width = getattr(door, "OverallWidth", None)
        building.doors.append(Door(
            id=door.GlobalId, name=door.Name or f"door-{door.id()}", storey=storey,
            center=tuple(float(v) for v in center), swing_direction=(float(swing[0]), float(swing[1])),
            operation_type=str(_door_operation(door)), width=float(width) * scale if width else 0.0,
            back_room=back_room, swing_room=swing_room))


# -- door-less passages: unfilled openings and virtual boundaries --------------------------------------
def _axes(xy):
    """(centre, unit long axis, long extent, short extent) of the minimum rotated rectangle of points."""
    from shapely.geometry import MultiPoint
    rect = MultiPoint([tuple(v) for v in xy]).minimum_rotated_rectangle
    if rect.geom_type != "Polygon":
        return None
    corners = np.asarray(rect.exterior.coords)[:4]
    e1, e2 = corners[1] - corners[0], corners[2] - corners[1]
    along, across = (e1, e2) if np.hypot(*e1) >= np.hypot(*e2) else (e2, e1)
    length, thickness = float(np.hypot(*along)), float(np.hypot(*across))
    if length < 1e-6:
        return None
    return corners.mean(axis=0), along / length, length, thickness


def _opening_stretches(model, building, finder, storey_of, step):
    """A stretch for every IfcOpeningElement that voids a wall and is filled by nothing, with a
    room either side of the wall there. Whether the robot fits through is decided on the grid.

    The wall gives the directions: exporters extrude an opening's body well beyond the wall, so
    its own box says nothing about which way is across."""
    import ifcopenshell.geom
    from birs_planner.bim.passages import PROBE_DEPTH, segment_stretch
    settings = ifcopenshell.geom.settings()
    settings.set("use-world-coords", True)
    walls = {e.id: e for e in building.elements if e.category in ("wall", "curtain_wall") and e.mesh is not None}
    stretches = []
    for opening in _reading(model.by_type("IfcOpeningElement")):
        voids = opening.VoidsElements
        if opening.HasFillings or not voids or not voids[0].RelatingBuildingElement.is_a("IfcWall"):
            continue
        wall = walls.get(voids[0].RelatingBuildingElement.GlobalId)
        try:
            # keep the shape alive while reading: its geometry does not own the vertex buffer
            shape = ifcopenshell.geom.create_shape(settings, opening)
            verts = np.array(shape.geometry.verts, dtype=float).reshape(-1, 3)
        except Exception:  # ifcopenshell raises its own types for geometry it cannot build
            verts = np.zeros((0, 3))
        wall_axes = _axes(wall.mesh.vertices[:, :2]) if wall is not None and len(wall.mesh.vertices) else None
        if not len(verts) or wall_axes is None:
            building.warnings.append(f"opening #{opening.id()}: no usable geometry (or its wall has none), skipped")
            continue
        wall_center, u, _, thickness = wall_axes
        n = np.array([-u[1], u[0]])
        t = verts[:, :2] @ u
        c = 0.5 * (t.min() + t.max()) * u + float(wall_center @ n) * n
        width = float(t.max() - t.min())
        storey = storey_of(opening)
        plus = finder.probe(c[0], c[1], n[0], n[1], storey, offset=0.5 * thickness)
        minus = finder.probe(c[0], c[1], -n[0], -n[1], storey, offset=0.5 * thickness)
        if not plus or not minus or plus == minus:
            continue
        reach = 0.5 * thickness + PROBE_DEPTH
        stretches.append(segment_stretch("opening", storey, minus, plus, c - 0.5 * width * u, c + 0.5 * width * u,
                                         n, reach, reach, step, opening.GlobalId))
    return stretches


def _boundary_points(rel, scale):
    """World (K, 3) points of a space boundary's connection surface, or None if unreadable.

    The surface is given in the object coordinates of the relating space. Extruded curves
    (what Revit writes) are rebuilt from the curve; other surfaces are triangulated.
    """
    import ifcopenshell.geom
    import ifcopenshell.util.placement as up
    geom = rel.ConnectionGeometry
    surface = getattr(geom, "SurfaceOnRelatingElement", None) if geom is not None else None
    space = rel.RelatingSpace
    if surface is None or space.ObjectPlacement is None:
        return None
    settings = ifcopenshell.geom.settings()
    to_world = _placement_matrix(space, scale)
    try:
        if surface.is_a("IfcSurfaceOfLinearExtrusion"):
            profile = surface.SweptCurve
            curve = getattr(profile, "Curve", None) or getattr(profile, "OuterCurve", None)
            shape = ifcopenshell.geom.create_shape(settings, curve)
            pts = np.array(shape.verts, dtype=float).reshape(-1, 3)
            d = np.asarray(surface.ExtrudedDirection.DirectionRatios, dtype=float)
            d = d / max(np.linalg.norm(d), 1e-12) * float(surface.Depth) * scale
            pts = np.vstack([pts, pts + d])
            position = np.array(up.get_axis2placement(surface.Position), dtype=float)
            position[:3, 3] *= scale
            to_world = to_world @ position
        else:
            shape = ifcopenshell.geom.create_shape(settings, surface)
            pts = np.array(shape.verts, dtype=float).reshape(-1, 3)
    except Exception:  # geometry ifcopenshell cannot build
        return None
    if not len(pts):
        return None
    return (to_world[:3, :3] @ pts.T).T + to_world[:3, 3]


def _virtual_stretches(model, building, finder, params, scale):
    """A stretch for every virtual space boundary (VIRTUAL, or an IfcVirtualElement) that stands
    across the lidar plane: between the two spaces an IfcVirtualElement bounds, else between the
    relating space and the room found on the other side."""
    from birs_planner.bim.passages import PROBE_DEPTH, segment_stretch
    elevation = {s.name: s.elevation for s in building.storeys}
    rooms = finder.rooms
    found, unreadable = [], 0
    spaces_of = {}
    for rel in _reading(model.by_type("IfcRelSpaceBoundary")):
        element = rel.RelatedBuildingElement
        if rel.PhysicalOrVirtualBoundary != "VIRTUAL" and not (element is not None
                                                                and element.is_a("IfcVirtualElement")):
            continue
        space = rel.RelatingSpace
        if space is None or space.GlobalId not in rooms:
            continue
        if element is not None:
            spaces_of.setdefault(element.GlobalId, [])
            if space.GlobalId not in spaces_of[element.GlobalId]:
                spaces_of[element.GlobalId].append(space.GlobalId)
        pts = _boundary_points(rel, scale)
        if pts is None:
            unreadable += 1
            continue
        room = rooms[space.GlobalId]
        lidar_z = elevation.get(room.storey, 0.0) + params.lidar_height
        if not (pts[:, 2].min() - 0.05 <= lidar_z <= pts[:, 2].max()):
            continue  # floor, ceiling, or a boundary that does not reach the lidar plane
        xy = pts[:, :2]
        c = xy.mean(axis=0)
        _, _, vt = np.linalg.svd(xy - c, full_matrices=False)
        u = vt[0]
        t = (xy - c) @ u
        if t.max() - t.min() < params.min_width:
            continue
        found.append((rel, element, room, c + t.min() * u, c + t.max() * u, np.array([-u[1], u[0]])))
    if unreadable:
        building.warnings.append(f"{unreadable} virtual space boundaries with geometry BIRS cannot read, skipped")
    stretches = []
    for rel, element, room, p0, p1, n in found:
        mid = 0.5 * (p0 + p1)
        plus = finder.probe(mid[0], mid[1], n[0], n[1], room.storey)
        minus = finder.probe(mid[0], mid[1], -n[0], -n[1], room.storey)
        if element is not None and len(spaces_of.get(element.GlobalId, ())) >= 2:
            pair = spaces_of[element.GlobalId][:2]
            other = pair[1] if pair[0] == room.id else pair[0]
        else:
            other = next((r for r in (plus, minus) if r and r != room.id), "")
        if not other or rooms[other].storey != room.storey:
            continue
        # orient from the -n side to the +n side
        a, b = (room.id, other) if (plus == other or minus == room.id) else (other, room.id)
        source = element.GlobalId if element is not None else rel.GlobalId
        stretches.append(segment_stretch("virtual", room.storey, a, b, p0, p1, n, PROBE_DEPTH, PROBE_DEPTH,
                                         params.resolution, source))
    return stretches
