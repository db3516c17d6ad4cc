"""Read an IFC once per stack start: a cache of imported models, keyed by content.

Importing an IFC (geometry, passages) takes seconds; loading the same model from a BIRS XML
database takes tens of milliseconds. Several nodes of one stack read the same building, so
the first one imports it and writes the result as a BIRS database under the cache directory;
the others wait for it (a file lock) and load that.

The key is the SHA-256 of the file's bytes, of the reader's own source files (a new BIRS
version re-imports) and of the passage parameters: a changed file, reader or parameter is
re-read, whatever the file's name or date. The cache holds BIRS XML only (validated on load,
nothing executable); a damaged entry is re-imported and replaced. Entries are written
atomically, mode 0600, in a directory of mode 0700.
"""
import fcntl
import hashlib
import os

from birs_planner.common.params import ros_home
from birs_planner.model.building import BuildingError
from birs_planner.bim.source import file_sha256

#: Source files whose content is part of the key (relative to this package).
_READER_FILES = ("ifc.py", "ifc_elements.py", "ifc_file.py", "ifc_findings.py", "ifc_geometry.py", "ifc_passages.py",
                 "ifc_spaces.py", "../model/building.py", "../model/elements.py", "../model/transitions.py", "xml.py",
                 "birs.xsd", "passages.py", "../grid/rasterize.py")
_reader_digest = None


def default_cache_dir():
    """``$ROS_HOME/birs/cache`` (ROS's own default for ROS_HOME: ~/.ros)."""
    return os.path.join(ros_home(), "birs", "cache")


def reader_digest():
    global _reader_digest
    if _reader_digest is None:
        h = hashlib.sha256()
        here = os.path.dirname(os.path.abspath(__file__))
        for name in _READER_FILES:
            with open(os.path.normpath(os.path.join(here, name)), "rb") as f:
                h.update(f.read())
        _reader_digest = h.hexdigest()
    return _reader_digest


def cache_key(path, passage_params, content_digest=None):
    """Hex key of (file content, reader version, passage parameters); ``content_digest`` is the
    file's SHA-256 when the caller has it."""
    h = hashlib.sha256()
    h.update((content_digest or file_sha256(path)).encode())
    h.update(reader_digest().encode())
    h.update(repr(sorted(passage_params.to_dict().items())).encode())
    return h.hexdigest()


def entry_path(cache_dir, path, key):
    stem = os.path.splitext(os.path.basename(path))[0]
    return os.path.join(cache_dir, f"{stem}-{key[:24]}.birs.xml")


def has_entry(path, cache_dir, passage_params=None):
    """True when the cache holds IFC ``path`` as it is now (read_ifc would only load it)."""
    from birs_planner.bim.passages import PassageParams
    try:
        return os.path.exists(entry_path(cache_dir, path, cache_key(path, passage_params or PassageParams())))
    except OSError:
        return False


def read_ifc(path, cache_dir, passage_params=None, progress=None, import_ifc=None):
    """The building of IFC ``path``, imported at most once per content (see the module doc).

    ``import_ifc(path, progress, passage_params, cache_dir)`` does the actual import on a miss
    (it keeps the grids it rasterises in the same directory).
    """
    from birs_planner.bim import xml
    from birs_planner.bim.passages import PassageParams
    passage_params = passage_params or PassageParams()
    try:
        os.makedirs(cache_dir, mode=0o700, exist_ok=True)
        content_digest = file_sha256(path)
        key = cache_key(path, passage_params, content_digest)
    except OSError as exc:
        raise BuildingError(f"{path}: cannot use the model cache {cache_dir}: {exc}") from None
    target = entry_path(cache_dir, path, key)
    with open(target + ".lock", "a") as lock:
        os.chmod(target + ".lock", 0o600)
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            if progress:
                progress(f"waiting for another reader of {os.path.basename(path)} (model cache)")
            fcntl.flock(lock, fcntl.LOCK_EX)
        if os.path.exists(target):
            try:
                building = xml.read(target)
                building.source, building.source_candidates = os.path.abspath(path), []
                building.source_sha256 = content_digest
                building.warnings = _read_notes(target)
                if progress:
                    progress(f"loaded {os.path.basename(path)} from the model cache")
                return building
            except BuildingError as exc:
                if progress:
                    progress(f"damaged model cache entry, re-importing: {exc}")
        building = import_ifc(path, progress, passage_params, cache_dir)
        building.source_sha256 = content_digest
        _write_notes(target, building.warnings)
        xml.write(building, target)
        os.chmod(target, 0o600)
        _prune(cache_dir, path, target)
        return building


def _read_notes(target):
    """The importer's warnings, kept beside the entry (the database format has no place for them)."""
    try:
        with open(target + ".warnings", encoding="utf-8") as f:
            return [line.rstrip("\n") for line in f if line.strip()]
    except OSError:
        return []


def _write_notes(target, warnings):
    tmp = target + ".warnings.tmp"
    with open(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600), "w", encoding="utf-8") as f:
        f.write("".join(w.replace("\n", " ") + "\n" for w in warnings))
    os.replace(tmp, target + ".warnings")


def _prune(cache_dir, path, keep):
    """Drop older entries of the same file name (an edited model leaves one per version)."""
    stem = os.path.splitext(os.path.basename(path))[0] + "-"
    for name in os.listdir(cache_dir):
        full = os.path.join(cache_dir, name)
        if not (name.startswith(stem) and name.endswith(".birs.xml") and full != keep
                and len(name) == len(os.path.basename(keep))):
            continue
        try:
            with open(full + ".lock", "a") as lock:
                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)  # nobody is reading or writing it
                for victim in (full, full + ".warnings", full + ".lock"):
                    if os.path.exists(victim):
                        os.unlink(victim)
        except OSError:
            pass
