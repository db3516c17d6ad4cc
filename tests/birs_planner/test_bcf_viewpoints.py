"""A BCF finding opens on its own storey: each viewpoint rendered through the source IFC's geometry.

The check is a one-ray rendering of the image centre: from the viewpoint's camera, along its
direction, through the triangles ifcopenshell.geom makes of the source IFC, as a BIM viewer
draws the viewpoint: only the components its visibility shows (spaces when its hints say so,
never openings), only what lies on the visible side of every clipping plane. The first surface
hit must belong to the finding's storey (its floor, a wall, its space...) and not be a roof.
"""
import math

import numpy as np
import pytest

from birs_planner import bim

from birs_planner.reporting import bcf_export
from conftest import shared_path

MODELS = ["AC20-FZK-Haus.ifc", "Office_A_20110811.ifc"]


class Scene:
    """Every triangle of an IFC's products in world coordinates, with the product it belongs to."""

    def __init__(self, path):
        import ifcopenshell
        import ifcopenshell.geom
        self.model = ifcopenshell.open(str(path))
        settings = ifcopenshell.geom.settings()
        settings.set("use-world-coords", True)
        products = [p for p in self.model.by_type("IfcProduct") if p.Representation and not p.is_a("IfcOpeningElement")]
        iterator = ifcopenshell.geom.iterator(settings, self.model, 2, include=products,
                                              geometry_library="hybrid-cgal-simple-opencascade")
        triangles, owners = [], []
        assert iterator.initialize()
        while True:
            shape = iterator.get()
            verts = np.asarray(shape.geometry.verts, dtype=float).reshape(-1, 3)
            faces = np.asarray(shape.geometry.faces, dtype=np.int64).reshape(-1, 3)
            if len(faces):
                triangles.append(verts[faces])
                owners.extend([shape.id] * len(faces))
            if not iterator.next():
                break
        self.triangles = np.concatenate(triangles)
        self.owners = np.asarray(owners)

    def first_hit(self, origin, direction, planes=(), shown=None):
        """The product first hit by the ray (Möller-Trumbore), skipping points that a clipping plane
        (location, direction towards the side cut away) removes and products not ``shown`` (a set
        of GlobalIds; None: every product but the spaces); None when nothing is hit."""
        o, d = np.asarray(origin, float), np.asarray(direction, float)
        v0, e1, e2 = self.triangles[:, 0], self.triangles[:, 1] - self.triangles[:, 0], \
            self.triangles[:, 2] - self.triangles[:, 0]
        p = np.cross(d, e2)
        det = np.einsum("ij,ij->i", e1, p)
        ok = np.abs(det) > 1e-12
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        s = o - v0
        u = np.einsum("ij,ij->i", s, p) * inv
        q = np.cross(s, e1)
        v = (q @ d) * inv
        t = np.einsum("ij,ij->i", e2, q) * inv
        hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 1e-6)
        hit &= self.visible_mask(shown)
        points = o + t[:, None] * d
        for location, normal in planes:
            hit &= (points - np.asarray(location)) @ np.asarray(normal) <= 1e-9
        if not hit.any():
            return None
        return self.model.by_id(int(self.owners[np.where(hit)[0][np.argmin(t[hit])]]))


    def visible_mask(self, shown):
        ids = np.unique(self.owners)
        products = {i: self.model.by_id(int(i)) for i in ids}
        keep = {i for i, p in products.items()
                if (p.GlobalId in shown if shown is not None else not p.is_a("IfcSpace"))}
        return np.isin(self.owners, list(keep))


def shown_by(info):
    """GlobalIds a BCF 2.1 viewpoint shows (DefaultVisibility false + its exceptions), spaces
    only when its ViewSetupHints say so."""
    components = info.components
    assert components is not None and components.visibility.default_visibility is False
    shown = {c.ifc_guid for c in components.visibility.exceptions.component}
    return shown, bool(components.view_setup_hints and components.view_setup_hints.spaces_visible)


def storey_of(product):
    """The IfcBuildingStorey holding ``product`` (through the aggregates it is part of)."""
    import ifcopenshell.util.element as ue
    while product is not None and not product.is_a("IfcBuildingStorey"):
        product = ue.get_container(product) or ue.get_aggregate(product)
    return product


def in_a_roof(product):
    import ifcopenshell.util.element as ue
    while product is not None:
        if product.is_a("IfcRoof") or (product.is_a("IfcSlab") and product.PredefinedType == "ROOF"):
            return True
        product = ue.get_aggregate(product)
    return False


def one_finding_per_storey(building):
    """A new obstacle at the centre of the largest room of each storey that has rooms."""
    changes = []
    for level in building.storeys:
        rooms = [r for r in building.rooms_on(level.name) if r.contains(*r.center)]
        if rooms:
            room = max(rooms, key=lambda r: r.area_m2)
            changes.append(bim.MapChange(id=f"chg{len(changes) + 1}", kind="new_obstacle", center=tuple(room.center),
                                         size=(1.0, 1.0), room_id=room.id, cells=400))
    return changes


@pytest.mark.parametrize("name", MODELS)
def test_each_viewpoint_shows_the_findings_storey_not_the_roof(tmp_path, shared_ifc, name):
    from bcf.v2.bcfxml import BcfXml
    building = shared_ifc(name)
    building.changes = one_finding_per_storey(building)
    assert len(building.changes) >= 2, "the model should have rooms on two storeys at least"
    path = tmp_path / "findings.bcfzip"
    bcf_export.write_bcf(building, str(path))
    scene = Scene(shared_path("data", "ifc", name))
    expected = {f.title: f for f in bcf_export.findings(building)}
    looked, roof_without_cut = 0, 0
    with BcfXml.load(str(path)) as bcf:
        for handler in bcf.topics.values():
            finding = expected[handler.topic.title]
            (viewpoint,) = handler.viewpoints.values()
            info = viewpoint.visualization_info
            camera = info.orthogonal_camera
            eye = (camera.camera_view_point.x, camera.camera_view_point.y, camera.camera_view_point.z)
            look = (camera.camera_direction.x, camera.camera_direction.y, camera.camera_direction.z)
            planes = [((c.location.x, c.location.y, c.location.z), (c.direction.x, c.direction.y, c.direction.z))
                      for c in info.clipping_planes.clipping_plane]
            assert planes, f"{finding.title}: no clipping plane"
            shown, spaces_visible = shown_by(info)
            if not spaces_visible:
                shown = {g for g in shown if not scene.model.by_guid(g).is_a("IfcSpace")}
            hit = scene.first_hit(eye, look, planes, shown)
            assert hit is not None, f"{finding.title}: nothing under the camera"
            want = building.storey(finding.storey)
            got = storey_of(hit)
            assert got is not None and got.GlobalId == want.id, \
                f"{name}: {finding.title} on {want.name} opens on {hit.is_a()} {hit.Name} of {got and got.Name}"
            assert not in_a_roof(hit), f"{name}: {finding.title} opens on the roof ({hit.is_a()} {hit.Name})"
            assert eye[2] < planes[0][0][2] and eye[2] > want.elevation, "the camera stands on the storey, under the cut"
            looked += 1
            # what the old viewpoint (10 m above the floor, no cut) showed
            old = scene.first_hit((eye[0], eye[1], want.elevation + 10.0), look)
            roof_without_cut += old is not None and (in_a_roof(old) or storey_of(old).GlobalId != want.id)
    assert looked == len(building.changes)
    # the test can fail: without the cut, some storey of the model opened on the roof or a storey above
    assert roof_without_cut >= 1


def test_plan_cut_stays_under_the_next_storey():
    b = bim.Building(name="b", storeys=[bim.Storey("0", "ground", 0.0), bim.Storey("1", "low", 1.2),
                                        bim.Storey("2", "top", 5.0)])
    assert bcf_export.plan_cut(b, "ground") == (0.0, pytest.approx(0.7))  # 1.2 - CLEARANCE
    assert bcf_export.plan_cut(b, "low") == (1.2, pytest.approx(1.2 + bcf_export.PLAN_CUT))
    assert bcf_export.plan_cut(b, "top") == (5.0, pytest.approx(5.0 + bcf_export.PLAN_CUT))
    assert math.isclose(bcf_export.plan_cut(bim.Building(name="none"), "")[1], bcf_export.PLAN_CUT)
