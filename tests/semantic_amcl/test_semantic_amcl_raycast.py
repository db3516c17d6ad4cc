"""Class-aware ray casting: glass transparency, edge cases, fast caster vs exact reference."""
import math
import os

import numpy as np
import pytest

from conftest import shared_path
from semantic_amcl.map import MarchCaster, NativeCaster, ReferenceCaster, SensorMap, cast_ray

FAST = [NativeCaster, MarchCaster]  #: the exact fast casters, each checked against the reference
from semantic_amcl_helpers import bresenham_ranges, random_free_poses, synthetic_building


@pytest.fixture(scope="module")
def synthetic():
    return synthetic_building()


@pytest.fixture(scope="module")
def sample_grid(sample_building):
    from birs_planner.grid.rasterize import rasterize
    return rasterize(sample_building, resolution=0.05)


def agreement(grid, n_poses, n_beams, rng, max_range=30.0, transparent=("glass",), caster=MarchCaster):
    """(fraction of beams within one cell, max |difference| m, n beams) of ``caster`` vs reference."""
    smap = SensorMap.from_grid(grid, transparent)
    poses = random_free_poses(grid, n_poses, rng)
    x = np.repeat(poses[:, 0], n_beams)
    y = np.repeat(poses[:, 1], n_beams)
    a = (poses[:, 2:3] + np.linspace(-math.pi, math.pi, n_beams, endpoint=False)[None, :]).ravel()
    fast_caster = caster(smap)
    fast = fast_caster.cast(x, y, a, max_range)
    # the native kernel's plain-walk fallback would also give the right answer: it must not be needed
    assert getattr(fast_caster, "last_fallbacks", 0) == 0
    ref = ReferenceCaster(smap).cast(x, y, a, max_range)
    d = np.abs(fast - ref)
    return float(np.mean(d <= grid.resolution)), float(d.max()), d.size


# -- semantics -----------------------------------------------------------------------------------
@pytest.mark.parametrize("caster", [ReferenceCaster] + FAST)
def test_lidar_sees_through_glass_to_the_wall_behind(synthetic, caster):
    # from the north corridor, straight north: the curtain wall (glass, y 12.9..13) and then the
    # garden wall at y = 15.0; a class-blind caster stops at the glass
    x0, y0 = 10.02, 11.51
    semantic = caster(SensorMap.from_grid(synthetic, ("glass",)))
    blind = caster(SensorMap.class_blind(synthetic))
    r_sem = float(semantic.cast(x0, y0, math.pi / 2, 20.0))
    r_blind = float(blind.cast(x0, y0, math.pi / 2, 20.0))
    glass_face = synthetic.origin[1] + synthetic.world_to_cell(0, 12.9)[1] * synthetic.resolution
    wall_face = synthetic.origin[1] + synthetic.world_to_cell(0, 15.0)[1] * synthetic.resolution
    assert r_sem == pytest.approx(wall_face - y0, abs=1e-9)
    assert r_blind == pytest.approx(glass_face - y0, abs=1e-9)
    # and towards the concrete at the west end of the north facade both agree
    r1 = float(semantic.cast(1.0, 11.5, math.pi / 2, 20.0))
    r2 = float(blind.cast(1.0, 11.5, math.pi / 2, 20.0))
    assert r1 == r2 < 2.0


def test_sensor_map_blocking_mask(synthetic):
    glass = synthetic.class_id("glass")
    smap = SensorMap.from_grid(synthetic, ["glass", "unobtainium"])
    occupied = synthetic.occupancy >= 50
    assert not smap.blocking[synthetic.classes == glass].any()
    assert smap.blocking[occupied & (synthetic.classes != glass)].all()
    assert not smap.blocking[~occupied].any()
    assert smap.missing_classes == ("unobtainium",)
    assert not smap.is_class_blind and SensorMap.class_blind(synthetic).is_class_blind
    # the cache key changes with the detectable set and with the map content
    other = synthetic.copy()
    other.occupancy[5, 5] = 100
    keys = {smap.key, SensorMap.class_blind(synthetic).key, SensorMap.from_grid(other, ["glass"]).key}
    assert len(keys) == 3
    assert SensorMap.from_grid(synthetic, ["glass"]).key == SensorMap.from_grid(synthetic.copy(), ["glass"]).key


@pytest.mark.parametrize("caster", [ReferenceCaster] + FAST)
def test_edge_cases(synthetic, caster):
    c = caster(SensorMap.from_grid(synthetic))
    # exact entry distance into an axis-aligned wall: east outline face at x = 23.8
    face = synthetic.origin[0] + synthetic.world_to_cell(23.8, 0)[0] * synthetic.resolution
    assert float(c.cast(20.123, 5.0, 0.0, 10.0)) == pytest.approx(face - 20.123, abs=1e-9)
    # oblique: the same face along 30 degrees
    assert float(c.cast(20.123, 5.0, math.radians(30), 10.0)) == pytest.approx((face - 20.123) / math.cos(math.radians(30)), abs=1e-9)
    assert float(c.cast(0.1, 5.0, 0.0, 10.0)) == 0.0  # starts inside the west wall
    assert float(c.cast(-3.0, 5.0, 0.0, 10.0)) == 10.0  # starts outside the grid
    assert float(c.cast(20.0, 5.0, 0.0, 1.5)) == 1.5  # wall beyond max range
    assert float(c.cast(10.0, 14.0, 0.0, 30.0)) == 30.0  # leaves the grid (outdoors, going east)
    assert float(c.cast(float("nan"), 5.0, 0.0, 7.0)) == 7.0
    # broadcasting keeps the shape
    assert c.cast(np.full((2, 3), 20.0), 5.0, np.zeros((2, 3)), 10.0).shape == (2, 3)


@pytest.mark.parametrize("caster", FAST)
def test_exact_traversal_never_slips_through_a_diagonal_one_pixel_wall(caster):
    from birs_planner.grid.gridmap import GridMap
    occ = np.zeros((80, 80), dtype=np.int8)
    idx = np.arange(80)
    occ[idx, 79 - idx] = 100  # anti-diagonal wall, one pixel wide, corners touching only
    grid = GridMap(occ, 0.1, (0.0, 0.0))
    smap = SensorMap.from_grid(grid)
    rng = np.random.default_rng(0)
    n = 400
    x, y = rng.uniform(0.2, 3.0, n), rng.uniform(0.2, 3.0, n)  # below the wall x + y < 7.9
    a = rng.uniform(0.1, math.pi / 2 - 0.1, n)  # towards it
    ref = ReferenceCaster(smap).cast(x, y, a, 20.0)
    fast = caster(smap).cast(x, y, a, 20.0)
    assert np.all(ref < 20.0) and np.all(fast < 20.0)  # every beam stops at the wall
    assert np.allclose(ref, fast, atol=1e-9)
    # ROS amcl's Bresenham steps diagonally through the corners and misses the wall on many beams
    bres = np.array([bresenham_ranges(smap, x[i], y[i], [a[i]], 20.0)[0] for i in range(n)])
    assert np.mean(bres >= 20.0) > 0.2


def test_cast_ray_function_matches_caster(synthetic):
    smap = SensorMap.from_grid(synthetic)
    assert cast_ray(smap, 10.02, 11.51, math.pi / 2, 20.0) == float(ReferenceCaster(smap).cast(10.02, 11.51, math.pi / 2, 20.0))


# -- fast vs reference -----------------------------------------------------------------------------
# Measured: 100 % of beams within one cell and max |difference| < 1e-9 m on every map below
# (the march caster is an exact traversal too; only a beam clipping a cell corner by < 1e-6
# cell could differ). The bound asserted is the issue's: >= 99 % within one cell.
@pytest.mark.parametrize("caster", FAST)
def test_fast_matches_reference_on_synthetic_building(synthetic, caster):
    rng = np.random.default_rng(1)
    frac, dmax, n = agreement(synthetic, 60, 60, rng, caster=caster)
    assert n == 3600 and frac >= 0.99 and dmax < 1e-6
    frac_blind, dmax_blind, _ = agreement(synthetic, 30, 60, rng, transparent=(), caster=caster)
    assert frac_blind >= 0.99 and dmax_blind < 1e-6


@pytest.mark.parametrize("caster", FAST)
def test_fast_matches_reference_on_sample_building(sample_grid, caster):
    assert (sample_grid.classes == sample_grid.class_id("glass")).any()
    frac, dmax, n = agreement(sample_grid, 40, 60, np.random.default_rng(2), caster=caster)
    assert n == 2400 and frac >= 0.99 and dmax < 1e-6


@pytest.mark.parametrize("caster", FAST)
@pytest.mark.parametrize("name", ["map.yaml", "willow-full.yaml"])
def test_fast_matches_reference_on_real_maps(name, caster):
    from birs_planner.grid.gridmap import load_map_yaml
    grid = load_map_yaml(str(shared_path("data", "maps", name)))
    frac, dmax, n = agreement(grid, 40, 60, np.random.default_rng(3), caster=caster)
    assert n == 2400 and frac >= 0.99 and dmax < 1e-6


def test_table_cache_on_disk(synthetic, tmp_path):
    smap = SensorMap.from_grid(synthetic)
    a = MarchCaster(smap, cache_dir=str(tmp_path))
    files = list(tmp_path.iterdir())
    assert len(files) == 1 and smap.key in files[0].name
    b = MarchCaster(smap, cache_dir=str(tmp_path))  # loaded, not rebuilt
    assert np.array_equal(a.table, b.table)
    files[0].write_bytes(b"garbage")  # a corrupt cache file is rebuilt, not fatal
    c = MarchCaster(smap, cache_dir=str(tmp_path))
    assert np.array_equal(a.table, c.table)


def test_native_tables_cached_on_disk_are_mapped_and_cast_the_same(synthetic, tmp_path, monkeypatch):
    from semantic_amcl.map import raycast_native
    smap = SensorMap.from_grid(synthetic)
    built = NativeCaster(smap, cache_dir=str(tmp_path))
    (path,) = tmp_path.iterdir()
    assert smap.key in path.name and raycast_native.TABLES_FORMAT in path.name
    builds = []
    monkeypatch.setattr(raycast_native, "native_tables", lambda *a: builds.append(a) or pytest.fail("rebuilt"))
    mapped = NativeCaster(smap, cache_dir=str(tmp_path))  # from the file, not built
    assert isinstance(mapped.table, np.memmap) and not mapped.table.flags.writeable
    poses = random_free_poses(synthetic, 200, np.random.default_rng(4))
    assert np.array_equal(built.cast(poses[:, 0], poses[:, 1], poses[:, 2], 30.0),
                          mapped.cast(poses[:, 0], poses[:, 1], poses[:, 2], 30.0))
    monkeypatch.undo()
    expected = np.array(built.table)
    del built, mapped  # their mappings; the file is replaced below, as any writer must (never in place)
    damaged = tmp_path / "damaged"
    damaged.write_bytes(b"garbage")
    os.replace(damaged, path)  # a damaged file is rebuilt and replaced
    again = NativeCaster(smap, cache_dir=str(tmp_path))
    assert np.array_equal(np.asarray(again.table), expected)
    assert np.array_equal(np.load(path), expected)


def test_native_table_cache_keeps_the_most_recently_used_maps(synthetic, tmp_path, monkeypatch):
    from semantic_amcl.map import raycast_native
    monkeypatch.setattr(raycast_native, "KEEP_CACHED_TABLES", 2)
    smap = SensorMap.from_grid(synthetic)
    for k in range(3):  # three "maps": the same grid under three keys
        NativeCaster(SensorMap(smap.grid, smap.transparent_classes, smap.blocking, key=f"map{k}"),
                     cache_dir=str(tmp_path))
    assert sorted(p.name.rsplit("_", 1)[1] for p in tmp_path.iterdir()) == ["map1.npy", "map2.npy"]


@pytest.mark.parametrize("shape, density", [((1, 1), 0.0), ((1, 1), 1.0), ((2, 7), 0.3), ((40, 30), 0.1),
                                            ((33, 77), 0.02), ((120, 3), 0.5), ((64, 64), 0.0), ((90, 140), 0.01)])
def test_native_table_build_is_numpys_entry_for_entry(shape, density):
    """The C build of the kernel's tables gives numpy's build_tables(packed=True) bit for bit
    (same float steps in the same order), on random masks of odd shapes, empty and full ones."""
    from semantic_amcl.map.raycast_march import build_tables
    from semantic_amcl.map.raycast_native import native_tables
    blocking = np.random.default_rng(hash(shape) % 2 ** 32).random(shape) < density
    assert np.array_equal(native_tables(blocking), build_tables(blocking, packed=True))


@pytest.mark.parametrize("name", ["synthetic", "willow-full.yaml"])
def test_native_table_build_on_real_maps(synthetic, name):
    from semantic_amcl.map.raycast_march import build_tables
    from birs_planner.grid.gridmap import load_map_yaml
    grid = synthetic if name == "synthetic" else load_map_yaml(str(shared_path("data", "maps", name)))
    smap = SensorMap.from_grid(grid)
    assert np.array_equal(NativeCaster(smap).table, build_tables(smap.blocking, packed=True))


def test_native_table_build_refuses_grids_too_large_for_16_bit_runs():
    from semantic_amcl.map.raycast_native import native_tables
    with pytest.raises(ValueError, match="too large"):
        native_tables(np.zeros((1, 65534), dtype=bool))


def test_native_tables_pack_signed_runs_and_codes(synthetic):
    """The kernel's uint32 entries (built directly) hold |run| and the code of the float64 march
    tables (the octant gives the run's sign, which is negative for rays towards -a)."""
    from semantic_amcl.map.raycast_march import RUN_UNIT
    smap = SensorMap.from_grid(synthetic)
    tables = MarchCaster(smap).table.reshape(8, -1)
    packed = NativeCaster(smap).table
    assert packed.dtype == np.uint32 and packed.shape == tables.shape
    run = np.floor(tables / RUN_UNIT)
    assert (run[2:4] < 0).any() and (run[0:2] > 0).any()  # both signs occur
    assert np.array_equal(packed >> 16, np.abs(run).astype(np.uint32))
    assert np.array_equal(packed & 0xFFFF, (tables - run * RUN_UNIT).astype(np.uint32))


@pytest.mark.parametrize("name", ["synthetic", "willow-full.yaml"])
def test_safe_jumps_are_safe(synthetic, name):
    """The fast caster's tables: from any point of a cell, along any direction of the octant a
    table block serves, the first blocking cell (or the grid's edge) is at least the tabulated
    safe distance away (what makes skipping ahead exact)."""
    from birs_planner.grid.gridmap import GridMap, load_map_yaml
    from semantic_amcl.map.raycast_march import BLOCK, OUTSIDE, RUN_UNIT, SAFE_SCALE
    grid = synthetic if name == "synthetic" else load_map_yaml(str(shared_path("data", "maps", name)))
    smap = SensorMap.from_grid(grid)
    caster = MarchCaster(smap)
    # the same grid with its edge made of walls: leaving the grid becomes a hit, as in the tables
    occ = np.full((grid.height + 2, grid.width + 2), 100, dtype=np.int8)
    occ[1:-1, 1:-1] = np.where(smap.blocking, 100, 0)
    res = grid.resolution
    walled = ReferenceCaster(SensorMap.class_blind(GridMap(occ, res, (grid.origin[0] - res, grid.origin[1] - res))))
    rng = np.random.default_rng(7)
    poses = random_free_poses(grid, 3000, rng)
    x, y, a = poses[:, 0], poses[:, 1], poses[:, 2]
    exact = walled.cast(x, y, a, 1e4) / res  # cells
    ux, uy = np.cos(a), np.sin(a)
    xmaj = np.abs(ux) >= np.abs(uy)
    ua, ub = np.where(xmaj, ux, uy), np.where(xmaj, uy, ux)
    block = np.where(xmaj, 0, 4) + np.where(ua > 0, 0, 2) + np.where(ub < 0, 1, 0)
    Hp, Wp = caster.padded_shape
    gx, gy = smap.to_grid_units(x, y)
    cx, cy = np.floor(gx).astype(int) + 1, np.floor(gy).astype(int) + 1
    cell = np.where(xmaj, cy * Wp + cx, cx * Hp + cy)  # row-major in the frame (transposed for y-major)
    entry = caster.table[block * Hp * Wp + cell]
    code = entry - np.floor(entry / RUN_UNIT) * RUN_UNIT
    assert np.all(code < OUTSIDE) and BLOCK > OUTSIDE
    safe = code / SAFE_SCALE
    assert np.all(exact >= safe - 1e-9)
    assert np.mean(safe) > 0.25 * np.mean(exact)  # and the jumps are worth having
