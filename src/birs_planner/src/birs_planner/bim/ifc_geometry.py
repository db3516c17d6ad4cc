"""Geometry of IFC products with ifcopenshell: world-space meshes, their footprints on the floor,
placements, and the axes of a set of points."""
import multiprocessing

import numpy as np

from birs_planner.model.elements import Mesh


def triangulate(model, products, geometry_library, threads=None, progress=None):
    """GlobalId -> Mesh in world coordinates (metres), openings subtracted, triangulated by
    ifcopenshell's ``geometry_library`` (the kernel of the import: bim.ifc.GEOMETRY_LIBRARY)."""
    import ifcopenshell.geom
    settings = ifcopenshell.geom.settings()
    settings.set("use-world-coords", True)
    meshes = {}
    if not products:
        return meshes
    threads = threads or max(1, min(4, multiprocessing.cpu_count()))
    iterator = ifcopenshell.geom.iterator(settings, model, threads, include=products,
                                          geometry_library=geometry_library)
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


def footprint(mesh):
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


def largest_polygon(shape):
    if shape is None:
        return None
    if shape.geom_type == "Polygon":
        return shape
    polys = [g for g in getattr(shape, "geoms", []) if g.geom_type == "Polygon"]
    return max(polys, key=lambda p: p.area) if polys else None


def placement_matrix(product, scale):
    import ifcopenshell.util.placement as up
    if product.ObjectPlacement is None:
        return None
    m = np.array(up.get_local_placement(product.ObjectPlacement), dtype=float)
    m[:3, 3] *= scale
    return m


def axes(xy):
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

