"""Damaged building files end in a valid model or a BuildingError naming the file, never a
traceback, a crashed interpreter or a hang: a bounded fuzz run (tests/fuzz_building.py, fixed
seed) and the regressions it found."""
import ctypes
import faulthandler
import os
import re
import shutil

import numpy as np
import pytest

import fuzz_building
from birs_planner import bim
from birs_planner.bim import isolated

#: seed 1's first cases, the same every run: the mix below (both outcomes) is fixed by the seed
FUZZ_CASES = 40
DUPLEX = os.path.join(fuzz_building.SHARED_IFC, "duplex.ifc")


def test_fuzzed_building_files_never_break_the_reader(capsys):
    result = fuzz_building.fuzz(seed=1, cases=FUZZ_CASES)
    with capsys.disabled():
        print(f"\nfuzz: {result['cases']} cases (seed 1): "
              + ", ".join(f"{n} {k}" for k, n in sorted(result["outcomes"].items())))
    assert not result["findings"], "\n".join(f"{f['outcome']}: {f['mutation']} of {f['source']} ({f['file']}): "
                                             f"{f['message']}\n{f['traceback']}" for f in result["findings"])
    assert result["cases"] == FUZZ_CASES
    assert result["outcomes"].get("error", 0) > 0 and result["outcomes"].get("model", 0) > 0, \
        "the mutations should both break files and leave some readable"
    shutil.rmtree(result["work_dir"], ignore_errors=True)


def _crash(path, progress=None):
    progress("about to crash")
    faulthandler.disable()  # pytest's handler would print a "Fatal Python error" dump of this expected crash
    ctypes.string_at(0)  # SIGSEGV, as ifcopenshell's kernel on a self-clipping solid


def test_a_crash_in_the_reader_is_an_error_not_a_dead_process(tmp_path):
    seen = []
    with pytest.raises(bim.BuildingError, match=r"model\.ifc: the IFC reader crashed \(SIGSEGV\)"):
        isolated.run(str(tmp_path / "model.ifc"), _crash, progress=seen.append)
    assert seen == ["about to crash"], "progress comes back from the child"


def _fails(path, progress=None):
    raise bim.BuildingError(f"{path}: line 3: bad")


def test_reader_errors_and_results_cross_the_process_boundary(tmp_path):
    with pytest.raises(bim.BuildingError, match=r"^x\.ifc: line 3: bad$"):
        isolated.run("x.ifc", _fails)
    assert isolated.run("x.ifc", lambda path, progress=None: {"rooms": [path] * 3}) == {"rooms": ["x.ifc"] * 3}


def _large(path, progress=None):
    for i in range(3):
        progress(f"step {i}")
    return np.arange(4_000_000, dtype=np.int64), path  # 32 MB: hundreds of pipe reads


def _nested(path, progress=None):
    # a child that runs a child itself (the map server's rasterize_file importing an IFC)
    return isolated.run(path, lambda p, progress=None: p.upper())


def test_large_results_and_nested_children_cross_the_process_boundary():
    seen = []
    array, path = isolated.run("big.ifc", _large, progress=seen.append)
    assert seen == ["step 0", "step 1", "step 2"] and path == "big.ifc"
    np.testing.assert_array_equal(array, np.arange(4_000_000, dtype=np.int64))
    assert isolated.run("x.ifc", _nested) == "X.IFC"  # the fork lock is not inherited held


@pytest.mark.skipif(not os.path.exists(DUPLEX), reason=f"shared data not available: {DUPLEX}")
def test_self_clipping_solid_found_by_the_fuzzer(tmp_path):
    """duplex.ifc with one IfcBooleanClippingResult clipping itself overflowed the kernel's stack."""
    text = open(DUPLEX, "rb").read()
    line = re.search(rb"^#(\d+)=IFCBOOLEANCLIPPINGRESULT\(\.DIFFERENCE\.,(#\d+),#\d+\);", text, re.M)
    case = tmp_path / "self_clipping.ifc"
    case.write_bytes(text[:line.start()] + b"#%s=IFCBOOLEANCLIPPINGRESULT(.DIFFERENCE.,%s,#%s);" % (
        line.group(1), line.group(2), line.group(1)) + text[line.end():])
    with pytest.raises(bim.BuildingError, match=r"self_clipping\.ifc: the IFC reader crashed \(SIG"):
        bim.read(str(case))


def test_wrong_typed_ifc_attribute_names_the_entity(tmp_path):
    """A door whose placement is a number instead of a reference (found by the fuzzer)."""
    text = open(fuzz_building.SAMPLE_IFC, "rb").read()
    m = re.search(rb"^#(\d+)=IFCDOOR\((.*)\);$", text, re.M)
    args = fuzz_building._split_args(m.group(2))
    args[5] = b"12."  # ObjectPlacement: an IfcObjectPlacement expected
    case = tmp_path / "wrong_type.ifc"
    case.write_bytes(text[:m.start()] + b"#" + m.group(1) + b"=IFCDOOR(" + b",".join(args) + b");" + text[m.end():])
    line = text[:m.start()].count(b"\n") + 1
    with pytest.raises(bim.BuildingError, match=rf"^{re.escape(str(case))}: line {line}: #{int(m.group(1))} IfcDoor "
                                                r".*not as the IFC schema defines it"):
        bim.read(str(case))


@pytest.mark.parametrize("value", ["NaN", "INF", "1e999"])
def test_non_finite_number_in_the_database_is_refused(tmp_path, sample_building, value):
    path = tmp_path / "db.birs.xml"
    bim.save(sample_building, path)
    text = path.read_text()
    first_door = re.search(r'<door [^>]*\by="([^"]+)"', text)
    path.write_text(text[:first_door.start(1)] + value + text[first_door.end(1):])
    with pytest.raises(bim.BuildingError, match=rf"{re.escape(str(path))}: door '[^']+': center must be 3 finite "
                                                r"numbers"):
        bim.read(str(path))
