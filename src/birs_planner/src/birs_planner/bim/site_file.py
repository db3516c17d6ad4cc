"""The site file: what a construction site has that the building model does not, such as a hoist,
or a lift the model gets wrong (issue 37). YAML:

    lifts:                       # (or the list alone)
      - name: hoist_north        # unique; a lift the model has within 2 m on those storeys is replaced
        x: 12.5                  # map frame, m: the spot it joins on every storey it serves
        y: 30.0
        storeys: [Level 1, Level 2]   # names or GlobalIds, at least two

Checked against the building: every storey must exist, and the spot must lie inside a room of
each storey it serves (a hoist outside the building cannot take the robot anywhere). Errors name
the file, the entry and what was expected (SiteFileError, a ValueError).
"""
import math

from birs_planner.common.params import read_yaml_list
from birs_planner.model.building import BuildingError
from birs_planner.model.transitions import SAME_LIFT_M, Transition, storeys_bottom_up


class SiteFileError(ValueError):
    """A site file that cannot be used; says which file, entry and field."""


def read_site_file(path, building):
    """[Transition] of the site file at ``path`` for ``building`` (validated)."""
    entries = read_yaml_list(path, "lifts", SiteFileError)
    order = [s.name for s in storeys_bottom_up(building)]
    out, names = [], set()
    for k, entry in enumerate(entries):
        where = f"{path}: lifts[{k}]"
        if not isinstance(entry, dict):
            raise SiteFileError(f"{where}: expected a mapping with name, x, y, storeys")
        unknown = set(entry) - {"name", "x", "y", "storeys"}
        missing = {"name", "x", "y", "storeys"} - set(entry)
        if unknown or missing:
            raise SiteFileError(f"{where}: " + "; ".join(
                ([f"unknown field(s) {', '.join(sorted(unknown))}"] if unknown else [])
                + ([f"missing field(s) {', '.join(sorted(missing))}"] if missing else [])))
        name = str(entry["name"]).strip()
        where = f"{path}: lift {name or k}"
        if not name or name in names:
            raise SiteFileError(f"{where}: a lift needs a name of its own")
        names.add(name)
        try:
            x, y = float(entry["x"]), float(entry["y"])
        except (TypeError, ValueError):
            raise SiteFileError(f"{where}: x and y must be numbers (m), got {entry['x']!r}, {entry['y']!r}") from None
        if not (math.isfinite(x) and math.isfinite(y)):
            raise SiteFileError(f"{where}: x and y must be finite")
        storeys = entry["storeys"]
        if not isinstance(storeys, list) or len(storeys) < 2:
            raise SiteFileError(f"{where}: storeys must list at least two storeys, got {storeys!r}")
        served = []
        for key in storeys:
            if not str(key).strip():
                raise SiteFileError(f"{where}: an empty storey name")
            try:
                storey = building.storey_name(str(key))
            except (KeyError, ValueError, BuildingError) as exc:
                raise SiteFileError(f"{where}: {exc.args[0] if exc.args else exc}") from None
            if building.room_at(x, y, storey) is None:
                raise SiteFileError(f"{where}: ({x:.2f}, {y:.2f}) is in no room of storey {storey}: outside the "
                                    "building, or in a wall")
            served.append(storey)
        out.append(Transition(id=f"site:{name}", name=name, kind="lift", position=(x, y),
                              storeys=sorted(dict.fromkeys(served), key=order.index), source=f"site file {path}"))
    return out


def with_site_lifts(found, declared):
    """``found`` (model.transitions.find_transitions) with the site file's lifts: a declared lift
    replaces a found one within SAME_LIFT_M that serves one of its storeys."""
    kept = [t for t in found if not any(
        t.kind == "lift" and math.hypot(t.position[0] - d.position[0], t.position[1] - d.position[1]) < SAME_LIFT_M
        and set(t.storeys) & set(d.storeys) for d in declared)]
    return declared + kept
