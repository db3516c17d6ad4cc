"""The static world: pybullet bodies built from the building model and extra obstacles.

All triangles of one material class are merged into one static trimesh body (split into
chunks below pybullet's vertex limit), so a 720-beam scan is one ``rayTestBatch`` call over a
handful of bodies and collisions are exact against the BIM geometry, not a grid.

Which elements become bodies:

* walls, curtain walls, windows, columns and furniture, from each element's mesh;
* doors are open: their leaf is *not* added, unless named in ``closed_doors`` (or "all"),
  which adds an oriented box filling the opening (the leaf's extent along and across the wall);
* elements of category "other" (slabs, roofs, stairs, railings...) only where they cross the
  lidar's plane (``scan_height`` above the floor), as the BIM grid has them: stairs and railings
  do, and a robot passing them must see them as its map does (left out, a stair the map has
  as solid was seen through, and on the duplex AMCL jumped to the mirror-image flat); a floor
  slab, whose top is the plane the robot drives on, does not;
* extra obstacles (config.Obstacle) as boxes standing on the floor.

One storey at a time: only the elements of the active storey (and those of no known storey)
become bodies, moved down by the storey's elevation so its floor is the plane z = 0 the robot
drives on; other storeys are not there at all. The triangles of every storey are kept
(StoreyTriangles: a few hundred kB a storey on Office_A, taken from one read of the model), and a
change of storey (``switch_storey``) builds the new storey's bodies (about 40 ms on Office_A) the
first time only: a storey left keeps its bodies, hidden (out of every ray's and robot's way).

Collision filter groups: glass (curtain walls, windows, glass obstacles) is in GROUP_GLASS,
everything else in GROUP_OPAQUE. The lidar's rays use ``LIDAR_MASK`` (glass is invisible to
it); UWB line-of-sight rays use ``LINE_OF_SIGHT_MASK`` (any element); a robot collides with
every body and every other robot (it queries each one explicitly). Robot ``i`` of a fleet is in
its own group ``robot_group(i)``, so a robot's lidar sees the other robots but not its own box
(``lidar_mask``).
"""
from dataclasses import dataclass, field
import math
from typing import Dict, List

import numpy as np
import pybullet

from birs_planner import bim
from birs_planner.bim import isolated

GROUP_OPAQUE = 1
GROUP_GLASS = 2
LIDAR_MASK = GROUP_OPAQUE
LINE_OF_SIGHT_MASK = GROUP_OPAQUE | GROUP_GLASS
#: The group pybullet's ray tests belong to (Bullet's default filter): a body is hit only when
#: its mask holds it.
RAY_GROUP = 1
#: Robots of one simulation: each has a group bit of its own from here (pybullet's groups are
#: signed 32-bit ints: bits 3 to 30).
_FIRST_ROBOT_BIT = 3
MAX_ROBOTS = 31 - _FIRST_ROBOT_BIT


def robot_group(index):
    """The collision filter group of robot ``index`` (0 <= index < MAX_ROBOTS)."""
    if not 0 <= index < MAX_ROBOTS:
        raise ValueError(f"robot index {index}: a simulation holds 1 to {MAX_ROBOTS} robots")
    return 1 << (_FIRST_ROBOT_BIT + index)


def lidar_mask(index, count):
    """What robot ``index``'s lidar sees among ``count`` robots: opaque bodies and the others."""
    return LIDAR_MASK | sum(robot_group(i) for i in range(count) if i != index)

#: Element categories turned into bodies (doors are handled by closed_doors).
BODY_CATEGORIES = ("wall", "curtain_wall", "window", "column", "furniture")
#: Categories turned into bodies only where they cross the lidar's plane (see the module doc).
PLANE_CATEGORIES = ("other",)

#: Faces per pybullet trimesh shape: 3 x this stays below pybullet's 131072-vertex limit.
MAX_FACES_PER_SHAPE = 40000

#: A closed door without a mesh: slab thickness and height (m).
DEFAULT_DOOR_THICKNESS = 0.2
DEFAULT_DOOR_HEIGHT = 2.1


@dataclass
class World:
    """Static bodies of one pybullet client."""

    client: int
    #: material class -> body ids (several when a material has more faces than one shape holds)
    bodies: Dict[str, List[int]] = field(default_factory=dict)
    closed_doors: List[str] = field(default_factory=list)  #: names of the doors closed by a slab
    #: the robots' collision bodies, by robot index (robot.DiffDriveRobot adds its own)
    robot_bodies: List[int] = field(default_factory=list)
    storey: str = ""  #: the storey the bodies are of
    #: storey -> (bodies, closed_doors) of the storeys left, hidden (see switch_storey)
    hidden: Dict[str, tuple] = field(default_factory=dict)

    @property
    def body_ids(self):
        return [b for ids in self.bodies.values() for b in ids]

    def material_of(self, body_id):
        for material, ids in self.bodies.items():
            if body_id in ids:
                return material
        return None


def box_mesh(cx, cy, yaw, size_x, size_y, z0, z1):
    """Triangle mesh (vertices (8, 3), faces (12, 3)) of an upright box, outward normals."""
    hx, hy = size_x / 2.0, size_y / 2.0
    c, s = math.cos(yaw), math.sin(yaw)
    corners = [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)]
    ring = [(cx + c * u - s * v, cy + s * u + c * v) for u, v in corners]
    vertices = np.array([(x, y, z0) for x, y in ring] + [(x, y, z1) for x, y in ring], dtype=np.float64)
    faces = np.array([[0, 2, 1], [0, 3, 2],  # bottom
                      [4, 5, 6], [4, 6, 7],  # top
                      [0, 1, 5], [0, 5, 4], [1, 2, 6], [1, 6, 5],
                      [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]], dtype=np.int32)
    return vertices, faces


def select_doors(building, closed_doors):
    """The building's doors named (by name or GlobalId) in closed_doors; ("all",) means every door."""
    names = [str(n).strip() for n in closed_doors if str(n).strip()]
    if any(n.lower() == "all" for n in names):
        return list(building.doors)
    chosen = []
    for name in names:
        hits = [d for d in building.doors if name in (d.id, d.name)]
        if not hits:
            known = ", ".join(sorted(d.name for d in building.doors)) or "none"
            raise ValueError(f"closed_doors: unknown door {name!r} (known: {known})")
        if len({d.id for d in hits}) > 1:
            raise ValueError(f"closed_doors: door name {name!r} is ambiguous; use the GlobalId")
        if hits[0] not in chosen:
            chosen.append(hits[0])
    return chosen


def door_slab(door, leaf=None):
    """A box closing the door opening, as (vertices, faces).

    Oriented by the door's swing direction (across the wall); its extent along and across the
    wall and its height are those of the leaf mesh when there is one.
    """
    ax, ay = door.swing_direction
    norm = math.hypot(ax, ay) or 1.0
    across = np.array([ax / norm, ay / norm])
    along = np.array([-across[1], across[0]])
    if leaf is not None and leaf.mesh is not None and len(leaf.mesh.vertices):
        xy = leaf.mesh.vertices[:, :2]
        u, v = xy @ along, xy @ across
        u0, u1, v0, v1 = u.min(), u.max(), v.min(), v.max()
        z0, z1 = leaf.mesh.z_range
        center = along * (u0 + u1) / 2 + across * (v0 + v1) / 2
        size_along, size_across = u1 - u0, max(v1 - v0, DEFAULT_DOOR_THICKNESS)
    else:
        center = np.array(door.center[:2], dtype=float)
        size_along, size_across = door.width or 1.0, DEFAULT_DOOR_THICKNESS
        z0, z1 = door.center[2], door.center[2] + DEFAULT_DOOR_HEIGHT
    yaw = math.atan2(along[1], along[0])
    return box_mesh(center[0], center[1], yaw, size_along, size_across, z0, z1)


@dataclass
class BuildingTriangles:
    """The triangles of one storey of a building that become static bodies, without the model.

    ``pieces``: material class -> list of (vertices, faces), moved down so the storey's floor is
    z = 0; ``closed_doors``: names of the doors closed by a slab; ``storey``: the storey's name."""

    pieces: Dict[str, list]
    closed_doors: List[str]
    storey: str

    @classmethod
    def of(cls, building, closed_doors=(), categories=BODY_CATEGORIES, storey="", scan_height=None):
        """The triangles of ``building``'s storey ``storey`` (name or GlobalId; "" = the one with
        the most rooms). ``scan_height`` (m above that floor): elements of PLANE_CATEGORIES whose
        height range contains it are kept too (None: none of them)."""
        level = building.storey(storey)
        name, floor = (level.name, level.elevation) if level is not None else ("", 0.0)
        lift = np.array([0.0, 0.0, floor])
        pieces = {}
        elements = building.elements_on(name)
        for element in elements:
            if element.mesh is None or not len(element.mesh.faces):
                continue
            if element.category in categories or (
                    element.category in PLANE_CATEGORIES and scan_height is not None
                    and element.mesh.crosses_height(floor + scan_height)):
                pieces.setdefault(element.material_class, []).append((element.mesh.vertices - lift,
                                                                      element.mesh.faces))
        leaves = {e.id: e for e in elements if e.category == "door"}
        doors = [d for d in select_doors(building, closed_doors) if bim.on_storey(d.storey, name)]
        for door in doors:
            vertices, faces = door_slab(door, leaves.get(door.id))
            pieces.setdefault("door", []).append((vertices - lift, faces))
        return cls(pieces, [d.name for d in doors], name)


@dataclass
class StoreyTriangles:
    """The BuildingTriangles of every storey of a building, and the storey a simulation starts on.

    ``storeys``: storey name -> its triangles, in the building's order (one entry "" for a
    building without storeys); ``ids``: storey GlobalId -> name."""

    storeys: Dict[str, BuildingTriangles]
    start: str
    ids: Dict[str, str] = field(default_factory=dict)

    @classmethod
    def of(cls, building, closed_doors=(), storey="", scan_height=None):
        """Every storey's triangles of ``building``; the start is ``storey`` (name or GlobalId;
        "" = the one with the most rooms; ValueError naming the known ones if there is none)."""
        start = building.storey_name(storey)
        names = [s.name for s in building.storeys] or [""]
        return cls({name: BuildingTriangles.of(building, closed_doors, storey=name, scan_height=scan_height)
                    for name in names}, start, {s.id: s.name for s in building.storeys})

    @classmethod
    def single(cls, triangles):
        """Only the storey of ``triangles`` (a BuildingTriangles)."""
        return cls({triangles.storey: triangles}, triangles.storey)

    def resolve(self, storey):
        """The name of storey ``storey`` (name or GlobalId); ValueError naming the known storeys
        when the building has no such storey ("" is one only of a building without storeys)."""
        storey = str(storey or "").strip()
        if storey in self.storeys:
            return storey
        if storey in self.ids:
            return self.ids[storey]
        known = ", ".join(name for name in self.storeys if name) or "none"
        raise ValueError(f"unknown storey {storey!r} (known: {known})" if storey
                         else f"no storey named (known: {known})")


def read_storeys(path, closed_doors=(), storey="", scan_height=None, cache_dir=None):
    """``StoreyTriangles.of`` the building file ``path``, read in a child process like
    read_triangles; errors (an unknown door or start storey too) are BuildingErrors naming the
    file."""
    return isolated.run(str(path), _read_in_child, closed_doors=tuple(closed_doors), storey=storey,
                        scan_height=scan_height, cache_dir=cache_dir, every_storey=True)


def read_triangles(path, closed_doors=(), storey="", scan_height=None, cache_dir=None):
    """``BuildingTriangles.of`` the building file ``path``, read in a child process
    (bim.isolated): the simulator then never holds the model, whose parse would leave its heap
    fragmented (about 10 MiB on Office_A). Errors (an unknown door or storey too) are
    BuildingErrors naming the file."""
    return isolated.run(str(path), _read_in_child, closed_doors=tuple(closed_doors), storey=storey,
                        scan_height=scan_height, cache_dir=cache_dir)


def _read_in_child(path, progress=None, closed_doors=(), storey="", scan_height=None, cache_dir=None,
                   every_storey=False):
    """read_triangles' and read_storeys' child."""
    try:
        building = bim.read(path, progress=progress, cache_dir=cache_dir)
        of = StoreyTriangles.of if every_storey else BuildingTriangles.of
        return of(building, closed_doors, storey=storey, scan_height=scan_height)
    except (ValueError, OSError) as exc:
        raise bim.BuildingError(f"{path}: {exc}") from None


def collect_triangles(building, obstacles=(), closed_doors=(), categories=BODY_CATEGORIES, storey="",
                      scan_height=None):
    """material class -> list of (vertices, faces) pieces, and the names of the closed doors:
    ``BuildingTriangles.of(building, ...)`` plus the extra obstacles' boxes."""
    triangles = BuildingTriangles.of(building, closed_doors, categories, storey, scan_height)
    return with_obstacles(triangles.pieces, obstacles), triangles.closed_doors


def with_obstacles(pieces, obstacles):
    """A copy of ``pieces`` with the boxes of extra obstacles (config.Obstacle) added."""
    out = {material: list(parts) for material, parts in pieces.items()}
    for ob in obstacles:
        out.setdefault(ob.material, []).append(box_mesh(ob.x, ob.y, ob.yaw, ob.size_x, ob.size_y, 0.0, ob.height))
    return out


def merge(pieces):
    """Concatenate (vertices, faces) pieces into one mesh."""
    vertices, faces, offset = [], [], 0
    for v, f in pieces:
        vertices.append(np.asarray(v, dtype=np.float64))
        faces.append(np.asarray(f, dtype=np.int64) + offset)
        offset += len(v)
    return np.concatenate(vertices), np.concatenate(faces)


def chunks(vertices, faces, max_faces=MAX_FACES_PER_SHAPE):
    """Split a mesh into re-indexed sub-meshes of at most max_faces faces."""
    for start in range(0, len(faces), max_faces):
        part = faces[start:start + max_faces]
        used, local = np.unique(part, return_inverse=True)
        yield vertices[used], local.reshape(-1, 3)


def static_trimesh_body(client, vertices, faces, group, mask=0xFFFF):
    shape = pybullet.createCollisionShape(
        pybullet.GEOM_MESH, vertices=vertices.tolist(), indices=faces.ravel().astype(int).tolist(),
        flags=pybullet.GEOM_FORCE_CONCAVE_TRIMESH, physicsClientId=client)
    if shape < 0:
        raise RuntimeError(f"pybullet refused a mesh of {len(vertices)} vertices")
    body = pybullet.createMultiBody(baseMass=0, baseCollisionShapeIndex=shape, physicsClientId=client)
    pybullet.setCollisionFilterGroupMask(body, -1, group, mask, physicsClientId=client)
    return body


def material_group(material):
    """The collision filter group of the static bodies of ``material``."""
    return GROUP_GLASS if material == "glass" else GROUP_OPAQUE


def build_world(client, triangles, obstacles=()):
    """Add the static bodies of ``triangles`` (BuildingTriangles) and of the extra obstacles to
    pybullet client ``client``."""
    world = World(client=client)
    _add_static(world, triangles, obstacles)
    return world


def switch_storey(world, triangles, obstacles=()):
    """Make ``world``'s static bodies those of ``triangles`` (BuildingTriangles of another storey)
    and its extra obstacles, in place: the robots and sensors holding the World see the new
    storey. The bodies of the storey left are kept, hidden: in no collision group, so no ray
    hits them, and out of ``body_ids``, which the robots test; a storey visited before is shown
    again as it was built (its obstacles are fixed), not rebuilt."""
    world.hidden[world.storey] = (world.bodies, world.closed_doors)
    _show(world, world.bodies, False)
    if triangles.storey in world.hidden:
        world.bodies, world.closed_doors = world.hidden.pop(triangles.storey)
        world.storey = triangles.storey
        _show(world, world.bodies, True)
    else:
        _add_static(world, triangles, obstacles)


def _show(world, bodies, shown):
    for material, ids in bodies.items():
        group, mask = (material_group(material), 0xFFFF) if shown else (0, 0)
        for body in ids:
            pybullet.setCollisionFilterGroupMask(body, -1, group, mask, physicsClientId=world.client)


def _add_static(world, triangles, obstacles):
    pieces = with_obstacles(triangles.pieces, obstacles)
    world.bodies, world.closed_doors, world.storey = {}, list(triangles.closed_doors), triangles.storey
    for material in sorted(pieces):
        vertices, faces = merge(pieces[material])
        world.bodies[material] = [static_trimesh_body(world.client, v, f, material_group(material))
                                  for v, f in chunks(vertices, faces)]
