"""Passages in the BIRS database (old databases still load), and the model cache: an IFC is
imported once per content; a changed file, a damaged entry or another reader is handled."""
import os
import shutil
import subprocess
import sys

import pytest
from lxml import etree

from birs_planner import bim
from birs_planner.bim import cache
from birs_planner.planning.store import BuildingStore
from conftest import ROOT, SAMPLE_IFC


def strip_to_old_format(path):
    """Rewrite a database as BIRS wrote it before passages existed: no <passages>, no w_opening."""
    tree = etree.parse(str(path))
    root = tree.getroot()
    for p in root.findall("passages"):
        root.remove(p)
    del root.find("weights").attrib["w_opening"]
    tree.write(str(path), xml_declaration=True, encoding="UTF-8")


def test_passages_round_trip_through_the_database(tmp_path, shared_ifc):
    b = shared_ifc("AC20-FZK-Haus.ifc")
    assert b.passages and b.passage_params["min_width"] == 0.7
    b.weights = b.weights.with_values(w_opening=3.5)
    path = tmp_path / "fzk.birs.xml"
    bim.save(b, path)
    again = bim.read(str(path))
    assert again == b
    assert again.weights.w_opening == 3.5
    assert [p.kind for p in again.passages] == [p.kind for p in b.passages]


def test_a_database_from_before_passages_still_loads(tmp_path, sample_building):
    path = tmp_path / "old.birs.xml"
    bim.save(sample_building, path)
    strip_to_old_format(path)
    old = bim.read(str(path))
    assert old.passages == [] and old.passage_params is None
    assert old.weights.w_opening == 2.0
    assert len(old.rooms) == len(sample_building.rooms)
    # people are told, once: birs_import's summary, the planner server's log
    from birs_planner.cli import format_summary
    assert "written before BIRS stored passages" in format_summary(old)
    store = BuildingStore.open(str(path), str(path))
    assert any("written before BIRS stored passages" in n for n in store.notes)


def test_passage_joining_an_unknown_room_is_rejected(tmp_path, shared_ifc):
    b = shared_ifc("AC20-FZK-Haus.ifc")
    path = tmp_path / "bad.birs.xml"
    bim.save(b, path)
    text = path.read_text().replace(f'room_a="{b.passages[0].room_a}"', 'room_a="nowhere"', 1)
    path.write_text(text)
    with pytest.raises(bim.BuildingError, match="passage .* joins unknown room 'nowhere'"):
        bim.read(str(path))


def test_an_old_database_gets_the_passages_of_its_ifc_and_keeps_site_knowledge(tmp_path, model_cache):
    ifc = tmp_path / "fzk.ifc"
    from conftest import shared_path
    shutil.copy(shared_path("data", "ifc", "AC20-FZK-Haus.ifc"), ifc)
    fresh = bim.read(str(ifc), cache_dir=model_cache)
    db = tmp_path / "fzk.birs.xml"
    fresh.rooms[0].last_scan = bim.parse_time("2026-11-30")
    bim.save(fresh, db)
    strip_to_old_format(db)
    store = BuildingStore.open(str(ifc), str(db), cache_dir=model_cache)
    assert [p.id for p in store.building.passages] == [p.id for p in fresh.passages]
    assert store.building.rooms[0].last_scan == bim.parse_time("2026-11-30")
    assert any("added" in n for n in store.notes)
    assert bim.read(str(db)).passage_params is not None  # persisted


def test_store_refuses_an_unknown_storey(tmp_path, sample_building):
    with pytest.raises(ValueError, match="unknown storey 'Level 9'.*Niveau 0"):
        BuildingStore(sample_building, str(tmp_path / "x.birs.xml"), storey="Level 9")


# -- the model cache ------------------------------------------------------------------------------------
@pytest.fixture
def counted_imports(monkeypatch):
    calls = []
    real = bim._import_ifc

    def spy(path, progress, params, cache_dir=None):
        calls.append(path)
        return real(path, progress, params, cache_dir)
    monkeypatch.setattr(bim, "_import_ifc", spy)
    return calls


def test_second_read_comes_from_the_cache(tmp_path, counted_imports):
    ifc = tmp_path / "sample.ifc"
    shutil.copy(SAMPLE_IFC, ifc)
    first = bim.read(str(ifc), cache_dir=str(tmp_path / "c"))
    second = bim.read(str(ifc), cache_dir=str(tmp_path / "c"))
    assert len(counted_imports) == 1
    assert second == first and second.source == str(ifc)
    entries = [n for n in os.listdir(tmp_path / "c") if n.endswith(".birs.xml")]
    assert len(entries) == 1
    assert os.stat(tmp_path / "c" / entries[0]).st_mode & 0o777 == 0o600
    assert os.stat(tmp_path / "c").st_mode & 0o777 == 0o700


def test_a_changed_file_or_other_parameters_are_imported_again(tmp_path, counted_imports):
    from birs_planner.bim.passages import PassageParams
    ifc = tmp_path / "sample.ifc"
    shutil.copy(SAMPLE_IFC, ifc)
    c = str(tmp_path / "c")
    bim.read(str(ifc), cache_dir=c)
    text = ifc.read_bytes().replace(b"CORRIDOR OUEST", b"CORRIDOR WEST", 1)
    ifc.write_bytes(text)
    changed = bim.read(str(ifc), cache_dir=c)
    assert len(counted_imports) == 2
    assert changed.room("W").long_name == "CORRIDOR WEST"
    # the stale entry of the old content is pruned
    assert len([n for n in os.listdir(c) if n.endswith(".birs.xml")]) == 1
    bim.read(str(ifc), cache_dir=c, passage_params=PassageParams(min_width=0.9))
    assert len(counted_imports) == 3


def test_a_damaged_entry_is_imported_again_and_replaced(tmp_path, counted_imports):
    ifc = tmp_path / "sample.ifc"
    shutil.copy(SAMPLE_IFC, ifc)
    c = tmp_path / "c"
    bim.read(str(ifc), cache_dir=str(c))
    entry = next(p for p in c.iterdir() if p.name.endswith(".birs.xml"))
    entry.write_text("<birs>half a fi")
    again = bim.read(str(ifc), cache_dir=str(c))
    assert len(counted_imports) == 2 and len(again.rooms) == 18  # of both storeys
    assert bim.read(str(entry)).name == again.name  # replaced by a valid entry


def test_readers_started_together_import_once(tmp_path):
    ifc = tmp_path / "sample.ifc"
    shutil.copy(SAMPLE_IFC, ifc)
    script = ("import sys; from birs_planner import bim\n"
              "b = bim.read(sys.argv[1], cache_dir=sys.argv[2], progress=lambda m: print(m, flush=True))\n"
              "print('rooms', len(b.rooms))\n")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(p) for p in sorted((ROOT / "src").glob("*/src"))] + [os.environ.get("PYTHONPATH", "")]))
    procs = [subprocess.Popen([sys.executable, "-c", script, str(ifc), str(tmp_path / "c")], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True, env=env) for _ in range(3)]
    outs = [p.communicate(timeout=120) for p in procs]
    assert all(p.returncode == 0 for p in procs), [o[1] for o in outs]
    from_cache = sum("from the model cache" in out for out, _ in outs)
    assert from_cache == 2, [out for out, _ in outs]
    assert all("rooms 18" in out for out, _ in outs)  # of both storeys


def test_an_unusable_cache_directory_is_a_clear_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    with pytest.raises(bim.BuildingError, match="cannot use the model cache"):
        bim.read(str(SAMPLE_IFC), cache_dir=str(blocker / "cache"))


def test_key_depends_on_content_not_name(tmp_path):
    from birs_planner.bim.passages import PassageParams
    a, b = tmp_path / "a.ifc", tmp_path / "b.ifc"
    shutil.copy(SAMPLE_IFC, a)
    shutil.copy(SAMPLE_IFC, b)
    assert cache.cache_key(str(a), PassageParams()) == cache.cache_key(str(b), PassageParams())
    assert cache.cache_key(str(a), PassageParams()) != cache.cache_key(str(a), PassageParams(max_gap=0.3))


def test_start_reading_fills_the_cache_in_a_child_and_only_when_needed(tmp_path, counted_imports):
    ifc = tmp_path / "sample.ifc"
    shutil.copy(SAMPLE_IFC, ifc)
    c = str(tmp_path / "c")
    pid = bim.start_reading(str(ifc), c)
    assert pid and pid != os.getpid()
    _, status = os.waitpid(pid, 0)
    assert os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0
    assert counted_imports == []  # the child imported, not this process
    assert cache.has_entry(str(ifc), c)
    assert bim.read(str(ifc), cache_dir=c).room("W").long_name == "CORRIDOR OUEST"
    assert counted_imports == []  # ... and this read was a cache load
    # nothing to start: already cached, a database, a missing file (read() reports that one)
    assert bim.start_reading(str(ifc), c) is None
    db = tmp_path / "sample.birs.xml"
    bim.save(bim.read(str(ifc), cache_dir=c), db)
    assert bim.start_reading(str(db), c) is None
    assert bim.start_reading(str(tmp_path / "missing.ifc"), c) is None


def test_a_child_that_cannot_import_leaves_the_error_to_the_callers_read(tmp_path):
    bad = tmp_path / "bad.ifc"
    bad.write_text("ISO-10303-21;\nnot an ifc\n")
    c = str(tmp_path / "c")
    pid = bim.start_reading(str(bad), c)
    _, status = os.waitpid(pid, 0)
    assert os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0  # quietly: no traceback on the node's log
    assert not cache.has_entry(str(bad), c)
    with pytest.raises(bim.BuildingError, match="bad.ifc"):
        bim.read(str(bad), cache_dir=c)
