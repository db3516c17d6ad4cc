"""The generated large floor (issue 19's test building): byte-reproducible IFC, and what the
importer reads of it: >= 400 rooms over 200 x 150 m in one indoor island, every kind of door and
door-less passage, glass curtain walls (a facade and an atrium)."""
import hashlib
import os
import pathlib

import pytest

from birs_planner import bim
from birs_planner.planning.planner import Planner
from conftest import ROOT, run_file

GENERATOR = ROOT / "src/birs_planner/data/generate_large_floor.py"


@pytest.fixture(scope="module")
def large_floor(tmp_path_factory):
    """(path, building) of the default 200 x 150 m floor, made and imported once: the file
    tests/run_all.sh made for the rostests ($BIRS_LARGE_FLOOR, the generator's default output,
    remade whenever the generator changes), imported through the stack's own model cache (which
    large_floor.test then finds warm); else made here."""
    made = os.environ.get("BIRS_LARGE_FLOOR", "")
    if made and os.path.exists(made):
        return pathlib.Path(made), bim.read(made, cache_dir=bim.default_cache_dir())
    out = tmp_path_factory.mktemp("large") / "large_floor.ifc"
    proc = run_file(GENERATOR, "-o", out)
    assert proc.returncode == 0, proc.stderr
    return out, bim.read(str(out), cache_dir=str(out.parent / "cache"))


def test_generator_output_is_byte_reproducible(tmp_path):
    digests = []
    for run in ("1", "2"):  # a smaller floor of the same kind: the same code, in seconds
        (tmp_path / run).mkdir()
        out = tmp_path / run / "floor.ifc"
        proc = run_file(GENERATOR, "-o", out, "--blocks-x", "2", "--blocks-y", "2",
                        "--width", "80", "--depth", "60", "--offices", "6")
        assert proc.returncode == 0, proc.stderr
        digests.append(hashlib.sha256(out.read_bytes()).hexdigest())
    assert digests[0] == digests[1]


def test_generator_refuses_blocks_too_small_for_the_offices(tmp_path):
    proc = run_file(GENERATOR, "-o", tmp_path / "x.ifc", "--width", "40", "--offices", "12")
    assert proc.returncode == 2
    assert "too small" in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "x.ifc").exists()


def test_large_floor_is_large_and_one_indoor_island(large_floor):
    _, b = large_floor
    (storey,) = [s.name for s in b.storeys]
    rooms = b.rooms_on(storey)
    assert len(rooms) >= 400
    xs = [x for r in rooms for x, _ in r.footprint]
    ys = [y for r in rooms for _, y in r.footprint]
    assert max(xs) - min(xs) >= 199.0 and max(ys) - min(ys) >= 149.0
    islands = b.islands(storey)
    assert len(islands) == 1 and len(islands[0]) == len(rooms)
    corridor = b.room("H2")
    assert max(x for x, _ in corridor.footprint) - min(x for x, _ in corridor.footprint) >= 199.0


def test_large_floor_has_every_kind_of_door_and_passage_and_glass(large_floor):
    _, b = large_floor
    ops = {d.operation_type for d in b.doors}
    assert {"SINGLE_SWING_LEFT", "SINGLE_SWING_RIGHT", "DOUBLE_DOOR_SINGLE_SWING", "DOUBLE_DOOR_DOUBLE_SWING",
            "SLIDING_TO_LEFT", "SLIDING_TO_RIGHT", "DOUBLE_DOOR_SLIDING", "FOLDING_TO_LEFT", "REVOLVING"} <= ops
    kinds = {}
    for p in b.passages:
        kinds[p.kind] = kinds.get(p.kind, 0) + 1
    assert kinds.get("opening", 0) >= 10 and kinds.get("open_boundary", 0) >= 60, kinds
    assert sum(bim.OUTSIDE in d.rooms for d in b.doors) == 2  # the entrances
    glass = [e for e in b.elements if e.material_class == "glass" and e.category == "curtain_wall"]
    assert len(glass) == 3
    assert any(w.material_class == "glass" for w in b.walls_of(b.room("ATRIUM")))


def test_a_route_across_the_floor_stays_indoors(large_floor):
    _, b = large_floor
    route = Planner(b).plan("B00-S1", "B44-N8", now="2026-12-01")
    assert not route.via_outside
    assert len(route.room_ids) >= 5
