"""Where a database's source IFC is, also after both were copied to another folder or machine.

A database records its source IFC three ways (``<birs source=... source_relative=...
source_sha256=...>``): the absolute path when it was written, the path relative to the
database's own folder, and the SHA-256 of the IFC's bytes. Reading it back, the candidates are,
in order: the absolute path, the relative one, and a file of the same name beside the database.
:func:`locate` takes the first candidate that exists and, when the hash is known, has that
content; otherwise it raises a BuildingError that lists what was looked for and why each
candidate was refused.
"""
import hashlib
import os

from birs_planner.model.building import BuildingError


def file_sha256(path):
    """Hex SHA-256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def relative_to(source, database_path):
    """``source`` relative to the database's folder ("" when there is no relative path)."""
    try:
        return os.path.relpath(os.path.abspath(source), os.path.dirname(os.path.abspath(database_path)))
    except ValueError:  # another drive (Windows); kept for completeness
        return ""


def candidates(stored, relative, database_path):
    """The places to look, best first, without duplicates."""
    folder = os.path.dirname(os.path.abspath(database_path))
    found = []
    for path in (stored, os.path.join(folder, relative) if relative else "",
                 os.path.join(folder, os.path.basename(stored)) if stored else ""):
        path = os.path.normpath(path) if path else ""
        if path and path not in found:
            found.append(path)
    return found


def best_guess(paths):
    """The first of ``paths`` that exists (no content check), else the first, else ""."""
    return next((p for p in paths if os.path.isfile(p)), paths[0] if paths else "")


def locate(building):
    """The path of ``building``'s source IFC, checked against its recorded hash; BuildingError
    naming every place looked at when none holds it."""
    paths = [p for p in [building.source] + list(building.source_candidates) if p]
    paths = [p for k, p in enumerate(paths) if p not in paths[:k]]
    if not paths:
        raise BuildingError("the database names no source IFC")
    refused = []
    for path in paths:
        if not os.path.isfile(path):
            refused.append(f"{path} (not found)")
            continue
        if not building.source_sha256:
            return path
        digest = file_sha256(path)
        if digest == building.source_sha256:
            return path
        refused.append(f"{path} (another file: SHA-256 {digest[:12]}...)")
    wanted = f" with SHA-256 {building.source_sha256[:12]}..." if building.source_sha256 else ""
    raise BuildingError(f"the source IFC{wanted} is not where the database says: looked for "
                        + "; ".join(refused))
