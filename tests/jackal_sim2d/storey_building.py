"""A small synthetic two-storey building for the simulator's storey and lift tests (the sample
building's storeys are not the tests' to rely on)."""
import functools

from birs_planner import bim
from jackal_sim2d.world import box_mesh

#: m: each storey is a 10 x 10 m hall walled all round (inner faces at 0.1 and 9.9).
HALL = 10.0
WALL = 0.2
#: Ground has a partition x = 6 (west face 5.9); First has none but a partition y = 8 (7.9 to
#: 8.1). Seen from the lift spot (2, 5) facing east, Ground's lidar hits x = 5.9, First's 9.9.
GROUND_PARTITION_X = 6.0
FIRST_PARTITION_Y = 8.0
LIFT_SPOT = (2.0, 5.0)


def wall(element_id, storey, elevation, x0, x1, y0, y1):
    vertices, faces = box_mesh((x0 + x1) / 2, (y0 + y1) / 2, 0.0, x1 - x0, y1 - y0, elevation, elevation + 3.0)
    return bim.Element(id=element_id, name=element_id, ifc_class="IfcWall", category="wall",
                       material_class="concrete", storey=storey, mesh=bim.Mesh(vertices, faces))


@functools.lru_cache(maxsize=None)
def two_storeys():
    """Storeys Ground (GlobalId g, 0 m) and First (f, 3 m), a hall each (see the constants).
    One Building for the run: tests must not modify it."""
    b = bim.Building(name="two storeys", storeys=[bim.Storey("g", "Ground", 0.0), bim.Storey("f", "First", 3.0)])
    square = [(0.0, 0.0), (HALL, 0.0), (HALL, HALL), (0.0, HALL)]
    for storey, elevation in (("Ground", 0.0), ("First", 3.0)):
        b.rooms.append(bim.Room(id=f"hall_{storey}", name=f"Hall {storey}", storey=storey, footprint=square,
                                center=(HALL / 2, HALL / 2), area_m2=HALL * HALL))
        half = WALL / 2
        b.elements += [wall(f"{storey}_s", storey, elevation, -half, HALL + half, -half, half),
                       wall(f"{storey}_n", storey, elevation, -half, HALL + half, HALL - half, HALL + half),
                       wall(f"{storey}_w", storey, elevation, -half, half, -half, HALL + half),
                       wall(f"{storey}_e", storey, elevation, HALL - half, HALL + half, -half, HALL + half)]
    b.elements.append(wall("partition_x", "Ground", 0.0, GROUND_PARTITION_X - WALL / 2, GROUND_PARTITION_X + WALL / 2,
                           0.0, HALL))
    b.elements.append(wall("partition_y", "First", 3.0, 0.0, HALL, FIRST_PARTITION_Y - WALL / 2,
                           FIRST_PARTITION_Y + WALL / 2))
    return b
