"""The CARMEN log reader on the real Radish logs and on bad input, and the maps built from them.

Intel map band (0.05 m, carmen_to_map defaults; measured 14 986 occupied cells): a wall drawn
one cell thick is ~20 cells per metre, and the same log mapped at 0.10 m gives 7 007 cells,
i.e. ~700 m of wall both ways; the count halving with the resolution is what lines do (areas
would quarter), so the walls are crisp. The band 12 500..17 500 (+-17 %) allows for parameter
tweaks but not for walls two cells thick (~30 000) or for eroded, broken walls (< 10 000, as
when the log's no-return code is used to clear: 12 100 with holes through the walls).
"""
import gzip
import math

import numpy as np
import pytest
from scipy import ndimage

from conftest import run_script, shared_path

from bim_map_merge import carmen, mapping

INTEL = ("data", "logs", "intel-corrected.log.gz")


@pytest.fixture(scope="module")
def intel():
    return carmen.read(shared_path(*INTEL))


@pytest.fixture(scope="module")
def intel_map(intel):
    return mapping.map_from_log(intel, resolution=0.05)


def flaser(n=4, ranges=None, pose=(1.0, 2.0, 0.5), t=10.0):
    r = ranges if ranges is not None else [1.5] * n
    fields = [len(r), *r, *pose, *pose, "%f" % t, "host", "%f" % t]
    return "FLASER " + " ".join(map(str, fields)) + "\n"


def test_reads_the_real_intel_log_with_its_quirks(intel):
    assert len(intel) == 910 and intel.n_beams == 180
    assert intel.poses.shape == (910, 3) and intel.ranges.shape == (910, 180) and intel.timestamps.shape == (910,)
    # 180 beams, 1 degree apart, from -90 degrees (CARMEN's start_angle)
    assert intel.angles[0] == pytest.approx(-math.pi / 2)
    assert np.diff(intel.angles) == pytest.approx(np.full(179, math.radians(1.0)))
    # non-monotonic timestamps are kept in file order and counted
    assert intel.non_monotonic == 4 and (np.diff(intel.timestamps) < 0).sum() == 4
    # the 81.83 m "no return" value is kept as is, above the no-return range
    assert intel.ranges.max() == pytest.approx(81.83, abs=1e-3)
    assert (intel.ranges >= intel.no_return_range).sum() == 4172
    assert intel.ranges[intel.ranges < 80].max() < 30.0
    assert intel.other_lines == {"PARAM": 2, "ODOM": 14541, "NEFF": 910} and intel.skipped == 0
    # first scan, straight from the file
    assert intel.poses[0] == pytest.approx((0.600266, -0.0320327, -0.354665))
    assert intel.line_numbers[0] > 1


def test_read_arrays_is_the_plain_array_form(tmp_path):
    log = tmp_path / "two.log"
    log.write_text(flaser(ranges=[1.0, 2.0, 81.83], pose=(1.0, 2.0, 0.5), t=5.0)
                   + flaser(ranges=[1.5, 2.5, 3.5], pose=(1.1, 2.0, 0.6), t=4.0))
    poses, ranges, angles, stamps = carmen.read_arrays(log)
    np.testing.assert_allclose(poses, [[1.0, 2.0, 0.5], [1.1, 2.0, 0.6]])
    np.testing.assert_allclose(ranges, [[1.0, 2.0, 81.83], [1.5, 2.5, 3.5]], rtol=1e-6)
    np.testing.assert_allclose(stamps, [5.0, 4.0])  # file order, even going back in time
    np.testing.assert_allclose(angles, -math.pi / 2 + math.pi / 2 * np.arange(3))  # 3 beams over 180 deg


def test_freiburg_beam_angles_come_from_its_param_line():
    path = shared_path("data", "logs", "freiburg-079-corrected.log.gz")
    with gzip.open(path, "rt") as f:
        head = [next(f) for _ in range(400)]  # PARAM lines and the first scans: no need for 4791
    params = {}
    for line in head:
        t = line.split()
        if t and t[0] == "PARAM":
            params[t[1]] = t[2]
    assert params["laser_front_laser_resolution"] == "0.5"
    angles = carmen.beam_angles(360, params)
    assert angles[0] == pytest.approx(-math.pi / 2) and angles[-1] == pytest.approx(math.radians(89.5))
    # without the PARAM line, CARMEN's guess from the beam count gives the same
    np.testing.assert_allclose(carmen.beam_angles(360), angles)
    assert carmen.beam_angles(181)[-1] == pytest.approx(math.pi / 2)


def test_bad_input_is_reported_clearly(tmp_path):
    with pytest.raises(carmen.CarmenError, match="no such file"):
        carmen.read(tmp_path / "missing.log")
    with pytest.raises(carmen.CarmenError, match="is a directory"):
        carmen.read(tmp_path)
    garbage = tmp_path / "garbage.log"
    garbage.write_text("hello world\nthis is not\n\x00\x01 a log\n")
    with pytest.raises(carmen.CarmenError, match=r"no FLASER lines in 3 lines"):
        carmen.read(garbage)
    truncated = tmp_path / "truncated.log.gz"
    with gzip.open(truncated, "wt") as f:
        f.write(flaser() * 50)
    truncated.write_bytes(truncated.read_bytes()[:-12])
    with pytest.raises(carmen.CarmenError, match="cannot read"):
        carmen.read(truncated)


def test_a_few_malformed_scans_are_skipped_with_their_line_numbers(tmp_path):
    log = tmp_path / "few_bad.log"
    lines = ["# CARMEN log\n", "PARAM robot_frontlaser_offset 0.0 nohost 0\n", flaser(t=1.0), "ODOM 0 0 0 0 0 0 1 h 1\n",
             "FLASER 4 1.0 2.0\n",  # truncated: line 5
             flaser(t=2.0), flaser(ranges=[1, "x", 3, 4]),  # a non-number: line 7
             "GARBAGE LINE\n", flaser(n=5, t=3.0),  # a different beam count: line 9
             flaser(pose=(1.0, "nan", 0.0)), flaser(t=0.5)]  # non-finite pose: 10; time going back
    log.write_text("".join(lines))
    got = carmen.read(log)
    assert len(got) == 3 and got.skipped == 4
    assert [n for n, _ in got.problems] == [5, 7, 9, 10]
    assert "fields" in got.problems[0][1] and "'x' is not a number" in got.problems[1][1]
    assert "first scan has 4" in got.problems[2][1] and "non-finite pose" in got.problems[3][1]
    assert list(got.line_numbers) == [3, 6, 11] and got.non_monotonic == 1
    assert got.other_lines == {"PARAM": 1, "ODOM": 1, "GARBAGE": 1}


def test_many_malformed_scans_are_an_error_naming_the_first_line(tmp_path):
    log = tmp_path / "bad.log"
    log.write_text(flaser() + "".join("FLASER 180 1 2 3\n" for _ in range(11)))
    with pytest.raises(carmen.CarmenError, match=r"bad.log:2: malformed FLASER line: 5 fields.*11 malformed"):
        carmen.read(log)
    only_bad = tmp_path / "only_bad.log"
    only_bad.write_text("FLASER four 1 2\n")
    with pytest.raises(carmen.CarmenError, match=r"only_bad.log:1: .*not an integer.*no valid scan"):
        carmen.read(only_bad)


def test_intel_map_has_crisp_single_cell_walls(intel, intel_map):
    occ = intel_map.occupancy()
    n_occupied = int((occ == 100).sum())
    assert 12_500 <= n_occupied <= 17_500  # see the module docstring
    # lines, not areas: half the cells at twice the cell size
    coarse = mapping.map_from_log(intel, resolution=0.10).occupancy()
    ratio = n_occupied / (coarse == 100).sum()
    assert 1.8 <= ratio <= 2.5
    # hardly any occupied cell is inside a 3x3 block of occupied cells (a wall > 2 cells thick)
    thick = ndimage.binary_erosion(occ == 100, structure=np.ones((3, 3), dtype=bool))
    assert thick.sum() < 0.03 * n_occupied
    # and there is a building: lots of free space, the walls bordering it
    assert (occ == 0).sum() > 150_000


def test_replaying_the_log_changes_few_cells(intel, intel_map):
    merged = mapping.map_from_log(intel, resolution=0.05)  # a private copy of the same map
    once = merged.occupancy()
    mapping.map_from_log(intel, merged=merged)  # the same 910 scans a second time
    twice = merged.occupancy()
    np.testing.assert_array_equal(once, intel_map.occupancy())  # deterministic
    changed = int((once != twice).sum())
    assert changed < 0.001 * merged.observed().sum()  # measured: 46 of ~227 000 observed cells
    assert abs(int((twice == 100).sum()) - int((once == 100).sum())) < 100


def test_carmen_to_map_cli(tmp_path):
    from birs_planner.grid import gridmap
    log = tmp_path / "small.log"
    # a laser in a 4 m x 2 m box, 5 poses: enough for a map
    scans = []
    for i in range(5):
        x = 1.0 + 0.5 * i
        ranges = []
        for a in np.radians(np.arange(-90, 90)):
            c, s = math.cos(a), math.sin(a)
            d = min((4.0 - x) / c if c > 1e-9 else 1e9, 1.0 / s if s > 1e-9 else 1e9, 1.0 / -s if s < -1e-9 else 1e9)
            ranges.append(round(d, 3))
        scans.append(flaser(ranges=ranges, pose=(x, 0.0, 0.0), t=float(i)))
    log.write_text("".join(scans))
    out = tmp_path / "map"
    r = run_script("bim_map_merge", "carmen_to_map", log, "--resolution", "0.05", "-o", out, "--png", timeout=120)
    assert r.returncode == 0, r.stderr
    grid = gridmap.load_map_yaml(out / "map.yaml")
    assert (out / "map.png").exists() and grid.resolution == 0.05
    c, row = grid.world_to_cell(4.02, 0.0)  # the end wall at x = 4 is occupied, the box inside free
    assert grid.occupancy[row, c] == 100
    c, row = grid.world_to_cell(3.0, 0.0)
    assert grid.occupancy[row, c] == 0
    assert "5 scans" in r.stdout
    # bad input: one line on stderr, exit code 2
    for args in ([tmp_path / "nope.log", "-o", out], [log, "-o", out, "--resolution", "0"],
                 [log, "-o", out, "--free-thresh", "0.7"]):
        r = run_script("bim_map_merge", "carmen_to_map", *args)
        assert r.returncode == 2, (args, r.stderr)
        assert r.stderr.strip().splitlines()[-1].startswith("carmen_to_map: error:"), r.stderr
        assert "Traceback" not in r.stderr
    assert run_script("bim_map_merge", "carmen_to_map", "--help").returncode == 0
