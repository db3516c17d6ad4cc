"""Findings for the BIM team, all or nothing: the BCF file, the as-found IFC and the mission
report of a building.

Used by ``birs_export`` (explicit paths) and the planner server's ``export`` service (files in
a directory under its export root). Every asked output is checked (its directory writable, the
source IFC there) and built in memory before the first file is written, so bad input leaves
no partial set of files; each file itself is written atomically.
"""
import datetime as _dt
import os
import re

from birs_planner import bim

from birs_planner.bim import as_found

from birs_planner.reporting import bcf_export

from birs_planner.reporting import report
from birs_planner.common.atomic_file import ensure_directory, writable_directory, writable_output, write_bytes

BCF_FILE, AS_FOUND_FILE = "findings.bcfzip", "as_found.ifc"
REPORT_FILES = (report.HTML_FILE, report.JSON_FILE)
#: names of export directories the service accepts (one path component, no "..")
EXPORT_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$")


def export(building, bcf=None, as_found_ifc=None, source_ifc=None, bcf_version="2.1",
           author=bcf_export.DEFAULT_AUTHOR, report_dir=None, now=None, pictures=()):
    """Write the asked outputs of ``building`` (a path each, or None; ``report_dir`` a directory
    for report.html and report.json, with ``pictures`` [(caption, PNG bytes)] appended); returns
    one line per output written, for people. Raises ValueError / BuildingError / OSError before
    writing anything when an output cannot be made."""
    if not (bcf or as_found_ifc or report_dir):
        raise ValueError("nothing to export: ask for the BCF file, the as-found IFC and/or the mission report")
    if not building.rooms:
        raise ValueError(f"the database of {building.name or 'the building'} has no rooms: nothing to export "
                         "(is it a BIRS database made from the building's IFC?)")
    bcf_export.check_version(bcf_version)
    for what, path in (("BCF file", bcf), ("as-found IFC", as_found_ifc)):
        if path:
            writable_output(path, what)
    if report_dir:
        writable_directory(report_dir, "report directory")
    model = as_found.build_as_found(building, source_ifc, now) if as_found_ifc else None
    found = bcf_export.findings(building)  # once: the BCF topics and the report list the same
    report_files = report.report_files(building, now, pictures, cache_dir=bim.default_cache_dir(), found=found) \
        if report_dir else None
    lines = []
    if bcf:
        count = bcf_export.write_bcf(building, bcf, bcf_version, author, found=found,
                                     snapshots=bcf_export.Snapshots(building, cache_dir=bim.default_cache_dir()))
        kinds = {}
        for finding in found:
            kinds[finding.kind] = kinds.get(finding.kind, 0) + 1
        detail = ", ".join(f"{n} {k.replace('_', ' ')}" for k, n in sorted(kinds.items())) or "nothing found"
        lines.append(f"wrote {bcf}: BCF {bcf_version}, {count} topic{'' if count == 1 else 's'} ({detail})")
    if model is not None:
        as_found.write_model(model, as_found_ifc)
        scanned = sum(1 for r in building.rooms if r.last_scan is not None)
        lines.append(f"wrote {as_found_ifc}: {model.schema} copy of {as_found.source_ifc(building, source_ifc)} "
                     f"with {len(building.equipment)} equipment item(s), {len(building.changes)} map change(s), "
                     f"{scanned} scan date(s)")
    if report_files is not None:
        ensure_directory(report_dir)
        for name, data in report_files.items():
            write_bytes(os.path.join(report_dir, name), data)
        lines.append(f"wrote {os.path.join(report_dir, report.HTML_FILE)} and {report.JSON_FILE}: "
                     f"{len(building.missions)} mission(s), "
                     f"{sum(1 for r in building.rooms if r.coverage is not None)} room(s) with coverage")
    return lines


def export_directory(root, name="", now=None):
    """The directory of one export under ``root``: ``name`` (checked: one plain path component)
    or, when empty, the time of the export (``now``, UTC) as YYYYmmdd-HHMMSS."""
    name = name.strip() or (now or _dt.datetime.now(_dt.timezone.utc)).strftime("%Y%m%d-%H%M%S")
    if not EXPORT_NAME.match(name):
        raise ValueError(f"export name {name!r}: use 1-64 letters, digits, '.', '_' or '-', not starting with "
                         "'.' (it is one directory under the export root)")
    return os.path.join(root, name)


def export_to_directory(building, root, name="", bcf_version="2.1", author=bcf_export.DEFAULT_AUTHOR, now=None):
    """The export service's work: BCF_FILE, the report (REPORT_FILES) and, when ``building`` names
    its source IFC, AS_FOUND_FILE in ``export_directory(root, name)`` (created). Returns
    (directory, files, lines)."""
    directory = export_directory(root, name, now)
    bcf_export.check_version(bcf_version)  # before the directory is made
    try:
        source = as_found.source_ifc(building)
    except bim.BuildingError as exc:
        source, why = None, str(exc)
    ensure_directory(directory, mode=0o755)
    bcf, ifc = os.path.join(directory, BCF_FILE), os.path.join(directory, AS_FOUND_FILE) if source else None
    lines = export(building, bcf, ifc, source, bcf_version, author, report_dir=directory, now=now)
    if source is None:
        lines.append(f"no as-found IFC: {why}")
    return directory, [p for p in (bcf, ifc) if p] + [os.path.join(directory, f) for f in REPORT_FILES], lines
