"""Grid messages: numpy cell arrays both ways, the same bytes on the wire as plain messages (so
rviz, rosbag and plain subscribers read them), and writable grids of their own after the trip."""
import io

import numpy as np
import pytest
from nav_msgs.msg import OccupancyGrid
from rospy.numpy_msg import numpy_msg

from birs_msgs.msg import SemanticMap
from birs_planner.ros import convert as rc
from birs_planner.grid.gridmap import GridMap


def wire(msg):
    buff = io.BytesIO()
    msg.serialize(buff)
    return buff.getvalue()


@pytest.fixture
def grid():
    rng = np.random.default_rng(3)
    occ = rng.choice(np.array([-1, 0, 100], dtype=np.int8), size=(7, 11))
    classes = rng.integers(0, 3, size=(7, 11)).astype(np.uint8)
    return GridMap(occ, 0.05, (-1.0, 2.0), classes, ["free", "concrete", "glass"], 0.0)


@pytest.mark.parametrize("to_msg, from_msg, plain", [
    (rc.gridmap_to_semantic_map, rc.semantic_map_to_gridmap, SemanticMap),
    (rc.gridmap_to_occupancy_grid, rc.occupancy_grid_to_gridmap, OccupancyGrid),
])
def test_numpy_grid_messages_are_plain_messages_on_the_wire(grid, to_msg, from_msg, plain):
    fast = to_msg(grid, "map", None, numpy_msg(plain))
    slow = to_msg(grid, "map", None, plain)
    data = wire(fast)
    assert data == wire(slow)
    for reader in (numpy_msg(plain)(), plain()):  # a numpy subscriber and a plain one (rviz, rostopic)
        back = from_msg(reader.deserialize(data))
        assert np.array_equal(back.occupancy, grid.occupancy)
        back.occupancy[0, 0] = 42  # its own array, not a view of the message's buffer
        if plain is SemanticMap:
            assert np.array_equal(back.classes, grid.classes) and back.class_names == grid.class_names
            back.classes[0, 0] = 2


def test_class_map_marks_only_occupied_cells(grid):
    msg = rc.gridmap_to_class_map(grid, "map", None, numpy_msg(OccupancyGrid))
    values = np.asarray(msg.data).reshape(grid.occupancy.shape)
    assert (values[grid.occupancy < 50] == 0).all()
    glass = (grid.occupancy >= 50) & (grid.classes == 2)
    assert (values[glass] == rc.CLASS_MAP_VALUES["glass"]).all()


def rviz_costmap_colour(value):
    """RGB rviz's "costmap" colour scheme gives an int8 cell value (rviz map_display.cpp)."""
    i = int(value) & 0xFF
    if i == 0 or i == 255:
        return None  # transparent
    if i <= 98:
        v = 255 * i // 100
        return (v, 0, 255 - v)
    if i == 99:
        return (0, 255, 255)
    if i == 100:
        return (255, 0, 255)
    if i <= 127:
        return (0, 255, 0)
    return (255, 255 * (i - 128) // (254 - 128), 0)


def test_each_material_has_its_own_rviz_colour_and_none_is_the_room_outlines_magenta():
    colours = {name: rviz_costmap_colour(v) for name, v in rc.CLASS_MAP_VALUES.items() if name != "free"}
    assert rviz_costmap_colour(rc.CLASS_MAP_VALUES["free"]) is None
    assert None not in colours.values() and len(set(colours.values())) == len(colours)
    assert (255, 0, 255) not in colours.values()
    assert colours["glass"] == (0, 255, 255)
    # far apart, so a screenshot tells them apart: every pair differs by >= 100 in some channel
    names = sorted(colours)
    for a in names:
        for b in names:
            if a < b:
                assert max(abs(x - y) for x, y in zip(colours[a], colours[b])) >= 100, (a, b)
