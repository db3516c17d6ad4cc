"""The BIM grid: classes at the lidar height, door openings, and map_server file round trips."""
import numpy as np
import pytest
import yaml

from birs_planner.grid import rasterize as bim_grid
from birs_planner.grid import gridmap
from conftest import SAMPLE_IFC, run_script, shared_path


@pytest.fixture(scope="module")
def sample_grid(sample_building):
    return bim_grid.rasterize(sample_building)


def cell(g, x, y):
    c, r = g.world_to_cell(x, y)
    return int(g.occupancy[r, c]), g.class_names[g.classes[r, c]]


def test_curtain_wall_cells_are_glass(sample_grid):
    g = sample_grid
    for x in (5.0, 20.0, 30.0, 55.0):
        assert cell(g, x, 30.0) == (100, "glass")
    glass = (g.classes == g.class_id("glass")) & (g.occupancy == 100)
    rows, _ = np.nonzero(glass)
    ys = g.origin[1] + (rows + 0.5) * g.resolution
    assert ys.min() > 29.8 and ys.max() < 30.2, "glass only along the north facade"
    # the concrete ends of that facade (x < 4, x > 56) are not glass
    assert cell(g, 2.0, 30.0) == (100, "concrete")


@pytest.mark.parametrize("name", [f"D{i:02d}" for i in range(1, 19)])
def test_every_door_opening_is_free(sample_grid, sample_building, name):
    door = next(d for d in sample_building.doors if d.name == name)
    x, y = door.center[0], door.center[1]
    sx, sy = door.swing_direction
    for along in (-0.4, 0.0, 0.4):  # across the 1.2 m opening (2 m for D02)
        for across in (-0.1, 0.0, 0.1):  # through the wall thickness
            px, py = x + along * -sy + across * sx, y + along * sx + across * sy
            assert cell(sample_grid, px, py)[0] == 0, f"{name} blocked at ({px:.2f}, {py:.2f})"


def test_walls_materials_and_furniture(sample_grid):
    g = sample_grid
    assert cell(g, 4.0, 10.0) == (100, "concrete")  # corridor wall, concrete block
    assert cell(g, 14.0, 20.0) == (100, "drywall")  # gypsum partition M102 | M103
    assert cell(g, 20.0, 15.0) == (100, "furniture")  # a desk, 0.75 m high, cut at 0.3 m
    assert cell(g, 10.0, 0.0) == (100, "concrete")  # window in the south facade: the sill is wall at 0.3 m
    assert cell(g, 30.0, 15.0) == (0, "free")
    assert cell(g, -0.9, 15.0)[0] == -1  # outside the building: unknown


def test_window_glass_appears_above_the_sill(sample_building):
    g = bim_grid.rasterize(sample_building, lidar_height=1.5)
    across_the_wall = [cell(g, 10.0, y) for y in np.arange(-0.1, 0.11, 0.05)]
    assert (100, "glass") in across_the_wall
    assert (100, "concrete") not in across_the_wall  # the wall is cut by the window opening


def test_closed_doors_are_door_leaves(sample_building):
    g = bim_grid.rasterize(sample_building, closed_doors=["D01"])
    assert cell(g, 4.0, 5.5) == (100, "door")
    assert cell(g, 4.0, 28.0)[0] == 0  # D04 still open
    with pytest.raises(ValueError, match="unknown door"):
        bim_grid.rasterize(sample_building, closed_doors=["D99"])


def test_resolution_is_respected(sample_building):
    g = bim_grid.rasterize(sample_building, resolution=0.1)
    assert g.resolution == 0.1 and abs(g.width * 0.1 - 66.2) < 0.2
    with pytest.raises(ValueError, match="resolution"):
        bim_grid.rasterize(sample_building, resolution=0)


def test_map_yaml_pgm_round_trip(tmp_path, sample_grid):
    gridmap.save_map(sample_grid, tmp_path)
    meta = yaml.safe_load((tmp_path / "map.yaml").read_text())
    assert meta["origin"] == [pytest.approx(sample_grid.origin[0]), pytest.approx(sample_grid.origin[1]), 0.0]
    assert meta["negate"] == 0 and meta["occupied_thresh"] == 0.65 and meta["free_thresh"] == 0.196
    back = gridmap.load_map_yaml(tmp_path / "map.yaml")
    assert (back.occupancy == sample_grid.occupancy).all()
    assert (back.classes == sample_grid.classes).all() and back.class_names == sample_grid.class_names
    assert back.origin == pytest.approx(sample_grid.origin) and back.resolution == sample_grid.resolution
    # the image is stored top row first, as map_server expects: the glass facade is near the top
    raw = (tmp_path / "map.pgm").read_bytes()
    assert raw.startswith(b"P5")


def _write_map(tmp_path, pixels, **meta):
    from PIL import Image
    Image.fromarray(np.asarray(pixels, dtype=np.uint8), mode="L").save(tmp_path / "m.pgm")
    (tmp_path / "m.yaml").write_text(yaml.safe_dump({"image": "m.pgm", "resolution": 0.5,
                                                     "origin": [1.0, 2.0, 0.0], **meta}))
    return tmp_path / "m.yaml"


def test_map_server_threshold_rules(tmp_path):
    # p = (255 - v) / 255: 0 -> 1.0 occupied, 254 -> free, 205 -> 0.196 (not < free_thresh) unknown
    path = _write_map(tmp_path, [[0, 254, 205, 100]], occupied_thresh=0.65, free_thresh=0.196)
    g = gridmap.load_map_yaml(path)
    assert g.occupancy.tolist() == [[100, 0, -1, -1]]  # 100 -> p = 0.61: unknown in trinary
    g = gridmap.load_map_yaml(_write_map(tmp_path, [[0, 254, 205, 100]], negate=1))
    assert g.occupancy.tolist() == [[0, 100, 100, -1]]
    g = gridmap.load_map_yaml(_write_map(tmp_path, [[0, 254, 100]], mode="scale"))
    assert g.occupancy[0, 0] == 100 and g.occupancy[0, 1] == 0 and 0 < g.occupancy[0, 2] < 100


def test_map_server_row_order_and_origin(tmp_path):
    g = gridmap.load_map_yaml(_write_map(tmp_path, [[0, 254], [254, 254]]))  # occupied pixel top-left
    assert g.occupancy[1, 0] == 100  # top image row = last map row
    c, r = g.world_to_cell(1.25, 2.75)  # origin (1, 2), 0.5 m cells
    assert (c, r) == (0, 1)


@pytest.mark.parametrize("content,expected", [
    ("image: m.pgm\n", "missing required key 'resolution'"),
    ("image: missing.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n", "image file not found"),
    ("image: m.pgm\nresolution: -1\norigin: [0, 0, 0]\n", "resolution must be > 0"),
    ("[unclosed", "not valid YAML"),
])
def test_bad_map_yaml(tmp_path, content, expected):
    (tmp_path / "bad.yaml").write_text(content)
    with pytest.raises(gridmap.MapFileError, match=expected):
        gridmap.load_map_yaml(tmp_path / "bad.yaml")


def test_real_maps_load(tmp_path):
    g = gridmap.load_map_yaml(shared_path("data", "maps", "map.yaml"))
    assert (g.width, g.height, g.resolution, g.origin) == (384, 384, 0.05, (-10.0, -10.0))
    assert (g.occupancy == 100).sum() == 870 and (g.occupancy == 0).sum() == 7903  # SOURCE.md counts
    willow = gridmap.load_map_yaml(shared_path("data", "maps", "willow-full.yaml"))
    assert (willow.width, willow.height) == (584, 526)


def test_birs_rasterize_cli(tmp_path):
    proc = run_script("birs_planner", "birs_rasterize", SAMPLE_IFC, "--resolution", "0.1", "-o", tmp_path)
    assert proc.returncode == 0, proc.stderr
    for name in ("map.pgm", "map.yaml", "classes.png", "classes.yaml", "preview.png"):
        assert (tmp_path / name).stat().st_size > 0
    g = gridmap.load_map_yaml(tmp_path / "map.yaml")
    assert "glass" in g.class_names and (g.classes == g.class_id("glass")).sum() > 400
    bad = run_script("birs_planner", "birs_rasterize", SAMPLE_IFC, "--resolution", "0", "-o", tmp_path)
    assert bad.returncode == 2 and "resolution" in bad.stderr


def test_cached_base_grid_gives_the_same_grid_and_passage_strips_stay_fresh(tmp_path, sample_building):
    import copy
    from birs_planner import bim
    cache = str(tmp_path / "grids")
    plain = bim_grid.rasterize(sample_building)
    first = bim_grid.rasterize(sample_building, cache_dir=cache)
    again = bim_grid.rasterize(sample_building, cache_dir=cache)
    assert first.digest() == again.digest() == plain.digest()
    assert len([n for n in (tmp_path / "grids").iterdir() if n.suffix == ".npz"]) == 1
    # a passage added later is drawn on the cached base: the gap behind it becomes free
    with_passage = copy.deepcopy(sample_building)
    with_passage.passages.append(bim.Passage(id="p", name="p", kind="opening", storey="Niveau 0", center=(-0.5, 10.0),
                                             normal=(1.0, 0.0), width=1.0, depth=0.8, room_a="x", room_b="y"))
    with_passage.passages[0].room_a, with_passage.passages[0].room_b = with_passage.rooms[0].id, with_passage.rooms[1].id
    g = bim_grid.rasterize(with_passage, cache_dir=cache)
    assert cell(plain, -0.8, 10.0)[0] == -1 and cell(g, -0.8, 10.0)[0] == 0
    assert len([n for n in (tmp_path / "grids").iterdir() if n.suffix == ".npz"]) == 1  # same base entry
    # a damaged entry is rebuilt
    entry = next(n for n in (tmp_path / "grids").iterdir() if n.suffix == ".npz")
    entry.write_bytes(b"not a numpy file")
    assert bim_grid.rasterize(sample_building, cache_dir=cache).digest() == plain.digest()


def test_preview_labels_only_the_rooms_of_the_grids_storey(shared_ifc):
    b = shared_ifc("Office_A_20110811.ifc")
    g = bim_grid.rasterize(b, storey="Level 1")
    names = {text.split("\n")[0] for _, _, text, _ in bim_grid.preview_labels(g, b, "Level 1")}
    assert "121" in names and "101" in names
    assert not any(n.startswith("2") for n in names), "a Level 2 room labelled on the Level 1 grid"
    assert len(names) == len(b.rooms_on("Level 1"))


def test_birs_rasterize_draws_the_storey_asked(tmp_path):
    path = shared_path("data", "ifc", "duplex.ifc")
    r = run_script("birs_planner", "birs_rasterize", path, "--storey", "Level 2", "-o", tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("storey Level 2:")
    assert (tmp_path / "preview.png").stat().st_size > 10_000
    bad = run_script("birs_planner", "birs_rasterize", path, "--storey", "Level 9", "-o", tmp_path)
    assert bad.returncode == 2 and "unknown storey 'Level 9'" in bad.stderr


def test_rasterize_file_reads_in_a_child_and_gives_the_same_grid(tmp_path, sample_building):
    """The map server's path: the model is read and rasterized in a child, the grid comes back."""
    from birs_planner import bim
    grid, storey = bim.rasterize_file(SAMPLE_IFC, "", str(tmp_path), resolution=0.1, closed_doors=("all",))
    expected = bim_grid.rasterize(sample_building, resolution=0.1, storey=storey, closed_doors=("all",))
    assert storey == sample_building.storey_name("")
    np.testing.assert_array_equal(grid.occupancy, expected.occupancy)
    np.testing.assert_array_equal(grid.classes, expected.classes)
    assert (grid.resolution, tuple(grid.origin), grid.class_names) == (
        expected.resolution, tuple(expected.origin), expected.class_names)
    # the caller's input errors come back as BuildingErrors naming the file, not tracebacks
    with pytest.raises(bim.BuildingError, match=r"sample_floor\.ifc: .*unknown storey 'Roof'"):
        bim.rasterize_file(SAMPLE_IFC, "Roof", str(tmp_path))
    with pytest.raises(bim.BuildingError, match=r"closed_doors: unknown door\(s\) nope"):
        bim.rasterize_file(SAMPLE_IFC, "", str(tmp_path), closed_doors=("nope",))
    with pytest.raises(bim.BuildingError, match="no such file"):
        bim.rasterize_file(str(tmp_path / "missing.ifc"))
