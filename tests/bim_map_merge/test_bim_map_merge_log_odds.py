"""bim_map_merge core: log-odds update and clamping, the inverse sensor model, exact traversal,
and the vectorised scan update against the per-beam reference loop."""
import math

import numpy as np
import pytest

from birs_planner.grid.gridmap import GridMap

from bim_map_merge import inverse_sensor_model as ism
from bim_map_merge import raycasting, scan_native, synthetic
from bim_map_merge.log_odds import LogOddsParams, logit, prior_log_odds, probability, to_occupancy
from bim_map_merge.merged_map import MergedMap

GLASS = 3


def corridor(length=40, occupied_col=None, cls=0):
    """A 1-row-high strip of 0.1 m free cells (BIM free), optionally one occupied cell."""
    occ = np.zeros((3, length), dtype=np.int8)
    classes = np.zeros_like(occ, dtype=np.uint8)
    if occupied_col is not None:
        occ[:, occupied_col] = 100
        classes[:, occupied_col] = cls
    return GridMap(occ, 0.1, (0.0, 0.0), classes)


def shoot(merged, distance, times=1, range_max=10.0):
    """One-beam scans along +x from (0.05, 0.15) (centre of cell (0, 1))."""
    for _ in range(times):
        merged.integrate_scan((0.05, 0.15, 0.0), [0.0], [distance], range_max)


def test_params_are_validated():
    with pytest.raises(ValueError, match="p_hit"):
        LogOddsParams(p_hit=0.4)
    with pytest.raises(ValueError, match="clamp_min"):
        LogOddsParams(clamp_min=0.9, clamp_max=0.8)
    with pytest.raises(ValueError, match="prior_free"):
        LogOddsParams(prior_free=0.0)
    with pytest.raises(ValueError, match="max_clear_range"):
        ism.SensorModelParams(max_clear_range=-1.0)
    with pytest.raises(dataclass_frozen_error()):
        LogOddsParams().p_hit = 0.9


def dataclass_frozen_error():
    import dataclasses
    return dataclasses.FrozenInstanceError


def test_prior_from_bim_and_back():
    p = LogOddsParams()
    occ = np.array([[0, 100, -1, 30, 70]], dtype=np.int8)
    L = prior_log_odds(occ, p)
    np.testing.assert_allclose(probability(L), [[0.2, 0.8, 0.5, 0.2, 0.8]], rtol=1e-6)
    # untouched BIM free space stays free, walls occupied, unknown unknown
    np.testing.assert_array_equal(to_occupancy(L, p), [[0, 100, -1, 0, 100]])


def test_repeated_hits_make_a_free_cell_occupied_and_clamp_exactly():
    m = MergedMap(corridor())
    p = m.params
    cell = (1, 20)  # the beam ends at x = 2.05 m: cell column 20
    assert m.occupancy()[cell] == 0
    shoot(m, 2.0)
    assert m.log_odds[cell] == pytest.approx(logit(0.2) + p.l_hit, abs=1e-6)
    shoot(m, 2.0)  # two hits: L(0.2) + 2 L(0.7) = +0.31 -> p = 0.58
    assert 0.5 < probability(m.log_odds[cell]) < p.occupied_threshold
    shoot(m, 2.0, times=20)
    assert m.log_odds[cell] == np.float32(logit(0.97))  # OctoMap clamping: exactly the upper bound
    assert m.occupancy()[cell] == 100
    assert m.hits[cell] == 22 and m.misses[cell] == 0
    # the cells before the end were crossed 22 times: clamped exactly at the lower bound
    assert m.log_odds[1, 10] == np.float32(logit(0.12))
    assert m.misses[1, 10] == 22 and m.hits[1, 10] == 0


def test_repeated_misses_make_an_occupied_cell_free_and_clamp_exactly():
    m = MergedMap(corridor(occupied_col=20, cls=2))  # a drywall cell the BIM has, gone on site
    cell = (1, 20)
    assert m.occupancy()[cell] == 100
    shoot(m, 3.0)
    assert m.log_odds[cell] == pytest.approx(logit(0.8) + m.params.l_miss, abs=1e-6)
    n_free = None
    for n in range(2, 30):
        shoot(m, 3.0)
        if n_free is None and m.occupancy()[cell] == 0:
            n_free = n
    # L(0.8) + n L(0.4) <= L(0.25): n >= (1.386 + 1.099) / 0.405 = 6.1 -> 7 misses
    assert n_free == 7
    assert m.log_odds[cell] == np.float32(logit(0.12))
    assert m.hits[1, 30] == 29  # the beam end, 3 m out


def test_hit_margin_keeps_a_thin_wall_behind_which_a_beam_ends():
    """A 0.1 m wall at x 2.0..2.1; the pose estimate is 0.08 m short, so every beam ends at 2.13 m,
    just behind the wall. Without a margin the wall's cell is cleared (a "missing" wall); with a
    0.15 m margin the last 0.15 m before a return are left alone, and far cells are still cleared."""
    wall = (1, 20)
    plain = MergedMap(corridor(occupied_col=20, cls=2))
    shoot(plain, 2.08, times=10)
    assert plain.occupancy()[wall] == 0 and plain.misses[wall] == 10
    careful = MergedMap(corridor(occupied_col=20, cls=2), sensor_params=ism.SensorModelParams(hit_margin=0.15))
    shoot(careful, 2.08, times=10)
    assert careful.occupancy()[wall] == 100 and careful.misses[wall] == 0
    assert careful.misses[1, 5] == 10 and careful.hits[1, 21] == 10  # cleared before it, hit behind it
    # with a margin the vectorised and native updates still equal the per-beam reference
    h2, m2 = careful.scan_cells((0.05, 0.15, 0.0), [0.0, 0.3, -0.2], [2.08, 1.0, 0.1], 10.0, method="loop")
    for method in ("fast", "native"):
        h1, m1 = careful.scan_cells((0.05, 0.15, 0.0), [0.0, 0.3, -0.2], [2.08, 1.0, 0.1], 10.0, method=method)
        np.testing.assert_array_equal(np.sort(h1), h2)
        np.testing.assert_array_equal(np.sort(m1), m2)
    with pytest.raises(ValueError, match="hit_margin"):
        ism.SensorModelParams(hit_margin=-0.1)


def test_glass_is_never_cleared_and_beams_pass_it():
    m = MergedMap(corridor(occupied_col=20, cls=GLASS))
    glass = (1, 20)
    before = m.log_odds[glass]
    shoot(m, 3.0, times=50)  # beams through the glass to x = 3 m
    assert m.log_odds[glass] == before  # never updated by a passing beam
    assert m.misses[glass] == 0 and m.hits[glass] == 0
    assert m.occupancy()[glass] == 100
    assert m.occupancy()[1, 30] == 100  # the beam went on through it and hit behind
    assert m.misses[1, 25] == 50  # and cleared the cells behind the glass
    shoot(m, 2.0, times=50)  # returns *inside* the glass cell (dirt, a mullion)
    assert m.log_odds[glass] == before  # no evidence for the glass either: the sensor cannot see it


def test_max_range_beams_clear_but_do_not_hit():
    m = MergedMap(corridor(length=60))
    shoot(m, 4.0, times=5, range_max=4.0)  # a reading of range_max: no return
    assert m.hits.sum() == 0
    assert m.misses[1, 40] == 5 and m.misses[1, 41] == 0  # cleared up to 4.0 m (x = 4.05), no further
    assert m.occupancy()[1, 35] == 0
    for no_return in (math.inf, math.nan, 99.0):
        m2 = MergedMap(corridor(length=60))
        shoot(m2, no_return, times=3, range_max=4.0)
        assert m2.hits.sum() == 0 and m2.misses[1, 40] == 3 and m2.misses[1, 41] == 0, no_return
    # a shorter max_clear_range clears less
    m3 = MergedMap(corridor(length=60), sensor_params=ism.SensorModelParams(max_clear_range=1.0))
    shoot(m3, math.inf, range_max=4.0)
    assert m3.misses[1, 10] == 1 and m3.misses[1, 11] == 0
    # no_return_clears=False (old SICK logs): no-returns are ignored altogether
    m4 = MergedMap(corridor(length=60), sensor_params=ism.SensorModelParams(no_return_clears=False))
    shoot(m4, math.inf, range_max=4.0)
    assert m4.misses.sum() == 0 and m4.scans == 1


def test_invalid_readings_are_ignored():
    m = MergedMap(corridor(), sensor_params=ism.SensorModelParams(range_min=0.1, nan_is_no_return=False))
    for r in (-math.inf, 0.05, -1.0, math.nan):
        shoot(m, r)
    assert m.hits.sum() == 0 and m.misses.sum() == 0
    with pytest.raises(ValueError, match="ranges for"):
        m.integrate_scan((0.0, 0.0, 0.0), [0.0, 0.1], [1.0], 10.0)
    with pytest.raises(ValueError, match="finite"):
        m.integrate_scan((math.nan, 0.0, 0.0), [0.0], [1.0], 10.0)


def test_one_update_per_cell_per_scan_and_hits_win():
    m = MergedMap(corridor())
    # two beams end in the same cell, a third passes through it to the end of the strip
    m.integrate_scan((0.05, 0.15, 0.0), [0.0, 0.0, 0.0], [2.0, 2.02, 3.5], 10.0)
    assert m.hits[1, 20] == 1 and m.misses[1, 20] == 0  # a hit beats a miss within one scan
    assert m.misses[1, 10] == 1  # crossed by three beams, counted once
    assert m.hits[1, 35] == 1


def test_traversal_is_4_connected_and_cannot_skip_a_diagonal_wall():
    # a one-cell diagonal wall (8-connected staircase) from (0, 0) to (19, 19)
    cells = {(i, i) for i in range(20)}
    rng = np.random.default_rng(3)
    for _ in range(300):
        # from below-right of the diagonal to above-left of it
        sx, sy = rng.uniform(5, 15), rng.uniform(0, 5)
        sx = max(sx, sy + 1.5)
        ex, ey = rng.uniform(0, 5), rng.uniform(5, 15)
        ex = min(ex, ey - 1.5)
        path = raycasting.traverse_loop(sx, sy, ex, ey)
        assert all(abs(a[0] - b[0]) + abs(a[1] - b[1]) == 1 for a, b in zip(path, path[1:]))
        assert cells & set(path), "beam slipped through the diagonal wall"
        _, col, row = raycasting.traverse(sx, sy, [ex], [ey])
        assert set(zip(col.tolist(), row.tolist())) == set(path)
    # exactly through a grid corner: rows step first, as in Amanatides-Woo
    assert raycasting.traverse_loop(0.5, 0.5, 2.5, 2.5) == [(0, 0), (0, 1), (1, 1), (1, 2), (2, 2)]
    _, col, row = raycasting.traverse(0.5, 0.5, [2.5], [2.5])
    assert sorted(zip(col.tolist(), row.tolist())) == [(0, 0), (0, 1), (1, 1), (1, 2), (2, 2)]


def test_vectorised_traversal_equals_the_loop_on_random_beams():
    rng = np.random.default_rng(7)
    sx, sy = 12.3, -4.7
    ex, ey = rng.uniform(-200, 200, 500), rng.uniform(-200, 200, 500)
    ex[:20] = sx + rng.uniform(-3, 3, 20)  # short beams, some within the start cell
    ey[:20] = sy + rng.uniform(-3, 3, 20)
    ex[20:30] = sx  # axis-aligned beams
    ey[30:40] = sy
    beam, col, row = raycasting.traverse(sx, sy, ex, ey)
    for b in range(ex.size):
        mine = sorted(zip(col[beam == b].tolist(), row[beam == b].tolist()))
        assert mine == sorted(raycasting.traverse_loop(sx, sy, ex[b], ey[b])), b


@pytest.mark.parametrize("method", ["fast", "native"])
def test_vectorised_and_native_scan_updates_equal_the_per_beam_loop_on_random_scans(method):
    world = synthetic.floor(width=12.0, height=8.0)  # walls, a glass wall, unknown outside
    rng = np.random.default_rng(11)
    angles = np.linspace(-math.pi, math.pi, 360, endpoint=False)
    tested, loop = MergedMap(world), MergedMap(world)
    for i in range(12):
        pose = (rng.uniform(0.5, 11.5), rng.uniform(0.5, 7.5), rng.uniform(-math.pi, math.pi))
        ranges = rng.uniform(0.05, 9.0, angles.size)
        ranges[rng.random(angles.size) < 0.1] = math.inf
        ranges[rng.random(angles.size) < 0.05] = math.nan
        ranges[rng.random(angles.size) < 0.05] = -math.inf
        h1, m1 = tested.scan_cells(pose, angles, ranges, 8.0, method=method)
        h2, m2 = loop.scan_cells(pose, angles, ranges, 8.0, method="loop")
        np.testing.assert_array_equal(np.sort(h1), h2)
        np.testing.assert_array_equal(np.sort(m1), m2)
        tested.apply(h1, m1)
        loop.apply(h2, m2)
    # the same cells, hence bit-identical log-odds and counts after 12 scans
    np.testing.assert_array_equal(tested.log_odds, loop.log_odds)
    np.testing.assert_array_equal(tested.hits, loop.hits)
    np.testing.assert_array_equal(tested.misses, loop.misses)
    assert tested.hits.sum() > 1000 and tested.misses.sum() > 10000  # the scans did reach the map


def native_equals_loop(shape, sx, sy, ex, ey, mx=None, my=None, is_return=None, updatable=None, scratch=None):
    """The C kernel's cells of these beams (cell coordinates) against the per-beam reference
    loop; returns the reference (sorted hits, sorted misses)."""
    ex, ey = np.atleast_1d(np.asarray(ex, dtype=float)), np.atleast_1d(np.asarray(ey, dtype=float))
    mx = ex if mx is None else np.atleast_1d(np.asarray(mx, dtype=float))
    my = ey if my is None else np.atleast_1d(np.asarray(my, dtype=float))
    is_return = np.ones(ex.size, dtype=bool) if is_return is None else np.asarray(is_return, dtype=bool)
    want_h, want_m = ism.beam_cells_loop(shape, sx, sy, ex, ey, mx, my, is_return, updatable)
    h, m = scan_native.beam_cells_native(shape, sx, sy, ex, ey, mx, my, is_return, updatable, scratch)
    assert h.dtype == m.dtype == np.int64
    np.testing.assert_array_equal(np.sort(h), want_h, err_msg=f"hits from ({sx}, {sy})")
    np.testing.assert_array_equal(np.sort(m), want_m, err_msg=f"misses from ({sx}, {sy})")
    return want_h, want_m


def test_native_cells_through_grid_corners_along_grid_lines_and_from_outside():
    """Beams whose every coordinate is a binary fraction, so many cross grid corners exactly (the
    tie rule decides the cell), run along grid lines, start on a line, have zero length, or start
    outside the 12 x 9 grid (on its edge lines, beyond them) and enter, leave or pass it by."""
    shape = (9, 12)
    scratch = ism.Scratch(9 * 12)  # one for all starts: consecutive calls reuse the stamps
    p, q = np.meshgrid(np.arange(-14, 15) / 2.0, np.arange(-14, 15) / 2.0)
    p, q = p.ravel(), q.ravel()  # end offsets: axis-parallel, diagonal, zero, any slope
    for sx in (-1.5, -1.0, 0.0, 0.5, 3.0, 5.25, 11.5, 12.0, 13.0):
        for sy in (-2.0, 0.0, 0.5, 2.0, 4.75, 8.5, 9.0, 10.5):
            ex, ey = sx + p, sy + q
            is_return = (np.arange(p.size) % 3) != 0
            # cleared part: the whole beam, half of it (exact) or nothing
            frac = np.choose(np.arange(p.size) % 4, [1.0, 0.5, 0.0, 1.0])
            native_equals_loop(shape, sx, sy, ex, ey, sx + frac * p, sy + frac * q, is_return, None, scratch)
    # rows step first through an exact corner (traverse_loop's tie rule), kept by the kernel
    _, misses = native_equals_loop(shape, 0.5, 0.5, 2.5, 2.5, is_return=[False])
    assert sorted(misses.tolist()) == [0, 12, 13, 25, 26]  # (0, 0), (0, 1), (1, 1), (1, 2), (2, 2)
    _, misses = native_equals_loop(shape, 3.0, 2.5, 0.5, 2.5, is_return=[False])  # from a line, leftwards
    assert sorted(misses.tolist()) == [24, 25, 26, 27]
    hits, misses = native_equals_loop(shape, 4.5, 4.5, 4.5, 4.5)  # zero length: the start cell, hit
    assert hits.tolist() == [4 * 12 + 4] and misses.size == 0


def test_native_cells_of_thousands_of_random_beams_with_and_without_transparent_cells():
    rng = np.random.default_rng(5)
    shape = (13, 17)
    updatable = rng.random(shape) > 0.2
    scratch = ism.Scratch(13 * 17)
    for trial in range(10):
        sx, sy = rng.uniform(-4.0, 21.0), rng.uniform(-4.0, 17.0)  # often outside the grid
        n = 500
        ex, ey = sx + rng.normal(0.0, 12.0, n), sy + rng.normal(0.0, 12.0, n)
        frac = rng.uniform(0.0, 1.0, n)
        frac[::5], frac[1::5] = 0.0, 1.0
        ex[::11], ey[1::11] = sx, sy  # axis-parallel
        is_return = rng.random(n) < 0.7
        native_equals_loop(shape, sx, sy, ex, ey, sx + frac * (ex - sx), sy + frac * (ey - sy), is_return,
                           updatable if trial % 2 else None, scratch)
    # every cell transparent: nothing at all
    hits, misses = native_equals_loop(shape, 5.5, 6.5, rng.uniform(-5, 20, 200), rng.uniform(-5, 20, 200),
                                      updatable=np.zeros(shape, dtype=bool), scratch=scratch)
    assert hits.size == misses.size == 0


@pytest.mark.parametrize("params", [
    ism.SensorModelParams(),
    ism.SensorModelParams(range_min=0.1, hit_margin=0.12),
    ism.SensorModelParams(max_range=3.0, max_clear_range=2.0),
    ism.SensorModelParams(nan_is_no_return=False, no_return_clears=False, hit_margin=0.5),
], ids=["default", "margin", "capped", "sick"])
def test_native_scan_update_equals_the_loop_for_every_kind_of_reading(params):
    world = synthetic.floor(width=6.0, height=4.0)  # the map spans -1..7 x -1..5 m
    m = MergedMap(world, sensor_params=params)
    rng = np.random.default_rng(2)
    angles = np.linspace(-math.pi, math.pi, 240, endpoint=False)
    specials = [0.0, 0.04, 0.1, 0.3, 2.0, 3.0, 5.0, 5.5, 6.0, math.inf, -math.inf, math.nan, -1.0, 1e9]
    for pose in [(3.0, 2.0, 0.3), (0.0, 0.0, 0.0), (-3.0, 2.0, 0.1), (9.5, -2.5, 2.0), (2.999, 1.0, -1.0)]:
        ranges = rng.uniform(0.0, 6.5, angles.size)
        ranges[::3] = rng.choice(specials, ranges[::3].size)
        want = m.scan_cells(pose, angles, ranges, 5.5, method="loop")
        got = m.scan_cells(pose, angles, ranges, 5.5, method="native")
        np.testing.assert_array_equal(np.sort(got[0]), want[0])
        np.testing.assert_array_equal(np.sort(got[1]), want[1])


def test_native_stamps_survive_consecutive_calls_and_the_wrap_around():
    world = synthetic.floor(width=6.0, height=4.0)
    m = MergedMap(world)
    angles = np.linspace(-math.pi, math.pi, 360, endpoint=False)
    poses = [(3.0, 2.0, 0.0), (1.0, 1.0, 0.5), (3.0, 2.0, 0.0), (5.0, 3.0, -1.0), (1.0, 1.0, 0.5)]
    scans = [(pose, synthetic.scan(world, pose, angles, 8.0)) for pose in poses]
    want = [m.scan_cells(pose, angles, ranges, 8.0, method="loop") for pose, ranges in scans]

    def check(i):
        pose, ranges = scans[i]
        hits, misses = m.scan_cells(pose, angles, ranges, 8.0, method="native")
        np.testing.assert_array_equal(np.sort(hits), want[i][0], err_msg=f"scan {i}")
        np.testing.assert_array_equal(np.sort(misses), want[i][1], err_msg=f"scan {i}")

    for i in range(len(scans)):  # the same scratch each time, cells left marked by the previous scans
        check(i)
    scratch = m._scratch
    int32_max = np.iinfo(np.int32).max
    scratch.stamp = int32_max - 1  # the next call uses the last stamp there is
    check(0)
    assert scratch.stamp == int32_max and scratch.marks.max() == int32_max
    check(1)  # wraps around: the marks are zeroed, the stamps start again
    assert scratch.stamp == 1 and set(np.unique(scratch.marks).tolist()) == {0, 1}
    for i in range(len(scans)):
        check(i)
    # the fast path's use of the same Scratch leaves the native marks alone
    m.scan_cells(scans[3][0], angles, scans[3][1], 8.0, method="fast")
    check(3)


def test_native_rejects_a_scratch_or_mask_of_another_grid():
    with pytest.raises(ValueError, match="scratch"):
        scan_native.beam_cells_native((4, 5), 1.5, 1.5, [3.0], [3.0], [3.0], [3.0], [True], None, ism.Scratch(19))
    with pytest.raises(ValueError, match="updatable"):
        scan_native.beam_cells_native((4, 5), 1.5, 1.5, [3.0], [3.0], [3.0], [3.0], [True], np.ones((4, 4), bool))
    with pytest.raises(ValueError, match="out of range"):
        scan_native.beam_cells_native((4, 5), 1.5, 1.5, [1e300], [3.0], [3.0], [3.0], [True])


def test_the_native_kernel_is_the_default_update(monkeypatch):
    calls = []
    real = scan_native.scan_cells_native
    monkeypatch.setattr(scan_native, "scan_cells_native", lambda *a, **kw: calls.append(1) or real(*a, **kw))
    m = MergedMap(corridor())
    shoot(m, 2.0)
    assert calls and m.hits[1, 20] == 1
    with pytest.raises(ValueError, match="unknown scan update method"):
        m.scan_cells((0.05, 0.15, 0.0), [0.0], [2.0], 10.0, method="numpy")


def test_beams_leaving_the_map_are_clipped():
    m = MergedMap(corridor(length=10))
    m.integrate_scan((0.05, 0.15, 0.0), [0.0, math.pi / 2, math.pi], [5.0, 5.0, 5.0], 10.0)
    assert m.hits.sum() == 0  # every end point is outside the 1 m x 0.3 m grid
    assert m.misses[1].sum() == 10  # the +x beam cleared its whole row
    m.integrate_scan((-3.0, 0.15, 0.0), [0.0], [3.5], 10.0)  # from outside the map, into it
    assert m.hits[1, 5] == 1


def test_cast_ranges_is_the_distance_to_the_first_blocking_cell():
    blocking = np.zeros((10, 10), dtype=bool)
    blocking[:, 7] = True
    r = raycasting.cast_ranges(blocking, 0.1, (0.0, 0.0), (0.25, 0.35, 0.0), [0.0, math.pi, math.pi / 4], 5.0)
    assert r[0] == pytest.approx(0.7 - 0.25)
    assert r[1] == math.inf  # nothing behind: the grid ends
    assert r[2] == pytest.approx((0.7 - 0.25) * math.sqrt(2))
