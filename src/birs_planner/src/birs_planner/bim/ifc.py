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

This module runs the import; its parts: opening the file (:mod:`.ifc_file`), meshes and
footprints (:mod:`.ifc_geometry`), elements (:mod:`.ifc_elements`), storeys, rooms and doors
(:mod:`.ifc_spaces`), stated passages (:mod:`.ifc_passages`), as-found items (:mod:`.ifc_findings`).
"""
import os

from birs_planner.bim.ifc_elements import element_products, read_elements
from birs_planner.bim.ifc_file import CURRENT, describe_current, open_ifc, reading
from birs_planner.bim.ifc_findings import read_findings
from birs_planner.bim.ifc_geometry import triangulate
from birs_planner.bim.ifc_passages import opening_stretches, virtual_stretches
from birs_planner.bim.ifc_spaces import RoomFinder, assign_walls, read_doors, read_rooms, space_boundaries, storey_of_product
from birs_planner.model.building import Building, BuildingError, check_model
from birs_planner.model.elements import Storey

#: ifcopenshell geometry kernel of the import: CGAL's simple kernel first (2-3x faster on the
#: extrusions and openings buildings are made of), Open CASCADE for what it cannot do; the grids
#: come out the same (tests/birs_planner/test_bim_ifc.py)
GEOMETRY_LIBRARY = "hybrid-cgal-simple-opencascade"


def read(path, threads=None, progress=None, passage_params=None, cache_dir=None):
    """IFC file -> :class:`Building`. Raises BuildingError with a one-line message.

    ``passage_params`` (:class:`birs_planner.bim.passages.PassageParams`) says how door-less
    passages are found; default: a Jackal's width plus clearance, the lidar at 0.3 m.
    ``cache_dir``: where the grids rasterised to find them are kept (see ``grid.rasterize``).

    ifcopenshell parses attribute values as the file writes them, not as the schema types
    them, so a malformed entity (a text where a reference belongs, a reference to the wrong
    class) breaks whatever reads it; that becomes a BuildingError naming the entity."""
    path = str(path)
    CURRENT.entity = None
    try:
        building = _read(path, threads, progress, passage_params, cache_dir)
    except BuildingError:
        raise
    except Exception as exc:
        raise BuildingError(f"{path}: {describe_current(path)}: not as the IFC schema defines it "
                            f"({type(exc).__name__}: {str(exc)[:200]})") from None
    finally:
        CURRENT.entity = None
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
    for s in reading(model.by_type("IfcBuildingStorey")):
        building.storeys.append(Storey(id=s.GlobalId, name=s.Name or s.LongName or s.GlobalId,
                                       elevation=float(s.Elevation or 0.0) * scale))
    storey_name = {s.id: s.name for s in building.storeys}

    def storey_of(product):
        s = storey_of_product(product, storey_cache)
        return storey_name.get(s.GlobalId, "") if s is not None else ""

    products = element_products(model)
    meshes = triangulate(model, list(spaces) + [p for p, _ in products], GEOMETRY_LIBRARY, threads, progress)
    read_elements(building, products, meshes, storey_of)
    room_shapes = read_rooms(building, spaces, meshes, path, area_scale, storey_of)

    boundaries = space_boundaries(model, set(room_shapes))
    assign_walls(building, boundaries, room_shapes)
    finder = RoomFinder(building, room_shapes)
    read_doors(building, model, scale, meshes, boundaries, finder, storey_of)

    # Door-less passages -----------------------------------------------------------------------
    from birs_planner.bim.passages import PassageParams, find_passages
    params = passage_params or PassageParams()
    stretches = (opening_stretches(model, building, finder, storey_of, params.resolution)
                 + virtual_stretches(model, building, finder, params, scale))
    building.passages = find_passages(building, stretches, params, progress, cache_dir)
    building.passage_params = params.to_dict()
    read_findings(building, model, path, scale, storey_of)
    return building
