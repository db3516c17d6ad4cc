"""Reading and writing the building model (birs_planner.model): IFC (bim.ifc, with the passages
found on its grid, bim.passages, and the model cache), the BIRS XML database (bim.xml), the
as-found IFC (bim.as_found). The model's names are re-exported here (``bim.Building``).

    from birs_planner import bim
    building = bim.read("sample_floor.ifc")        # or a .birs.xml database
    bim.xml.write(building, "sample_floor.birs.xml")

``read`` picks the reader from the file's first bytes, not its name. With ``cache_dir``
(nodes pass :func:`default_cache_dir`), an IFC is imported once per content and then loaded
from the model cache (:mod:`birs_planner.bim.cache`).
"""
import importlib
import os

from birs_planner.bim.cache import default_cache_dir
from birs_planner.bim import source
from birs_planner.model.building import Building, BuildingError
from birs_planner.model.elements import (CATEGORIES, CHANGE_KINDS, HAZARD_LEVELS, MATERIAL_CLASSES, MISSION_KINDS, MISSION_OUTCOMES,
                    OUTSIDE, PASSAGE_KINDS, Door, Element, Equipment, MapChange, Mesh,
                    Mission, Passage, Room, RoomCoverage, RoomVisit, Storey, format_time,
                    now_utc, on_storey, parse_time, point_in_polygon, polygon_area)

__all__ = ["read", "save", "xml", "Building", "BuildingError", "Door", "Element", "Equipment", "MapChange",
           "Mission", "RoomVisit", "RoomCoverage", "MISSION_KINDS", "MISSION_OUTCOMES",
           "Mesh", "Passage", "Room", "Storey", "OUTSIDE", "PASSAGE_KINDS", "HAZARD_LEVELS", "MATERIAL_CLASSES",
           "CATEGORIES",
           "CHANGE_KINDS", "parse_time", "format_time", "now_utc", "point_in_polygon", "polygon_area",
           "is_database", "default_cache_dir", "on_storey", "start_reading", "rasterize_file"]


def __getattr__(name):
    """``bim.xml`` on first use: lxml costs a node that never reads a database (AMCL, the
    follower, the locator) about 4 MiB."""
    if name == "xml":
        return _xml()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _xml():
    # import_module, not "from . import xml": that asks this module's __getattr__ first
    return importlib.import_module(__name__ + ".xml")


def _sniff(path):
    if not os.path.exists(path):
        raise BuildingError(f"{path}: no such file")
    if os.path.isdir(path):
        raise BuildingError(f"{path}: is a directory, expected an IFC file or a BIRS database")
    with open(path, "rb") as f:
        head = f.read(256).lstrip(b"\xef\xbb\xbf \t\r\n")
    if not head:
        raise BuildingError(f"{path}: empty file, expected an IFC file or a BIRS XML database")
    if head.startswith(b"<"):
        return "xml"
    return "ifc"  # the IFC reader gives the precise error for anything else


def is_database(path):
    """True when ``path`` is a BIRS XML database (as opposed to an IFC file)."""
    return _sniff(path) == "xml"


def read(path, progress=None, passage_params=None, cache_dir=None):
    """Read a building from an IFC file or a BIRS XML database.

    ``passage_params`` (:class:`birs_planner.bim.passages.PassageParams`) says how an IFC's door-less
    passages are found; ``cache_dir`` enables the model cache for IFC input.
    """
    path = str(path)
    if _sniff(path) == "xml":
        return _xml().read(path)
    if cache_dir:
        from birs_planner.bim import cache
        return cache.read_ifc(path, cache_dir, passage_params, progress, import_ifc=_import_ifc)
    building = _import_ifc(path, progress, passage_params)
    building.source_sha256 = source.file_sha256(path)  # a database made from it can find a moved copy
    return building


def start_reading(path, cache_dir, passage_params=None):
    """Begin ``read(path, passage_params=..., cache_dir=cache_dir)`` in a child process, which
    fills the model cache, and return its pid (reap it with ``os.waitpid`` after your own
    ``read``), or None when ``path`` is not an IFC file or the cache already holds it.

    A node calls this before its slow imports: on a cold stack start the import then runs
    while the other nodes are still starting, instead of after. The child reports nothing;
    the caller's own ``read`` gives any error (and re-imports if the child did not finish)."""
    try:
        if _sniff(path) != "ifc":
            return None
    except BuildingError:
        return None
    from birs_planner.bim import cache
    if cache.has_entry(path, cache_dir, passage_params):
        return None
    pid = os.fork()
    if pid == 0:
        try:
            read(path, passage_params=passage_params, cache_dir=cache_dir)
        except BaseException:  # noqa: B036  (the caller's own read() reports it)
            pass
        finally:
            os._exit(0)
    return pid


def _import_ifc(path, progress, passage_params, cache_dir=None):
    """The IFC import, in a child process (bim.isolated): a file that crashes ifcopenshell's
    native code gives a BuildingError here, not a dead node."""
    from birs_planner.bim import ifc, isolated  # ifcopenshell is only needed for IFC input
    try:
        import ifcopenshell.geom  # noqa: F401  (here, so the child starts with it loaded)
    except ImportError as exc:
        raise BuildingError(f"{path}: reading IFC needs ifcopenshell ({exc}); run 'make setup' and use "
                            "the project venv (.venv/bin on PATH)") from None
    return isolated.run(path, ifc.read, progress=progress, passage_params=passage_params, cache_dir=cache_dir)


def save(building, path):
    """Write the BIRS XML database atomically; returns the absolute path."""
    return _xml().write(building, path)


def rasterize_file(path, storey="", cache_dir=None, progress=None, **options):
    """(grid, storey name) of the building file ``path`` (IFC or database), read and rasterized
    (``grid.rasterize.rasterize(..., **options)``) in a child process (bim.isolated).

    For a node that needs the grid and not the model (the map server): the model's parse
    leaves the heap of the process that read it fragmented (about 10 MiB on Office_A, more on a
    large floor, which glibc cannot give back); here that heap ends with the child. Errors are
    BuildingErrors naming the file."""
    from birs_planner.bim import isolated
    return isolated.run(str(path), _read_and_rasterize, progress=progress, storey=storey, cache_dir=cache_dir,
                        options=options)


def _read_and_rasterize(path, progress=None, storey="", cache_dir=None, options=None):
    """rasterize_file's child."""
    from birs_planner.grid.rasterize import rasterize
    options = dict(options or {})
    site_file = options.pop("site_file", "")
    try:
        model = read(path, progress=progress, cache_dir=cache_dir)
        name = model.storey_name(storey)
        if site_file:  # its hoists' cars are floor too
            from birs_planner.bim.site_file import read_site_file, with_site_lifts
            from birs_planner.model.transitions import find_transitions
            options["transitions"] = with_site_lifts(find_transitions(model), read_site_file(site_file, model))
        return rasterize(model, storey=name, cache_dir=cache_dir, **options), name
    except (ValueError, OSError) as exc:  # an unknown storey or door, an unreadable file: input, not a bug
        raise BuildingError(f"{path}: {exc}") from None
