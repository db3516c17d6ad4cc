"""Door-less passages an IFC model states: unfilled openings and virtual space boundaries, as
stretches for :func:`birs_planner.bim.passages.find_passages` to decide on the BIM grid."""
import numpy as np

from birs_planner.bim.ifc_file import reading
from birs_planner.bim.ifc_geometry import axes, placement_matrix


def opening_stretches(model, building, finder, storey_of, step):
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
    for opening in reading(model.by_type("IfcOpeningElement")):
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
        wall_axes = axes(wall.mesh.vertices[:, :2]) if wall is not None and len(wall.mesh.vertices) else None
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
    to_world = placement_matrix(space, scale)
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


def virtual_stretches(model, building, finder, params, scale):
    """A stretch for every virtual space boundary (VIRTUAL, or an IfcVirtualElement) that stands
    across the lidar plane: between the two spaces an IfcVirtualElement bounds, else between the
    relating space and the room found on the other side."""
    from birs_planner.bim.passages import PROBE_DEPTH, segment_stretch
    elevation = {s.name: s.elevation for s in building.storeys}
    rooms = finder.rooms
    found, unreadable = [], 0
    spaces_of = {}
    for rel in reading(model.by_type("IfcRelSpaceBoundary")):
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
