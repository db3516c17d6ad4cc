"""What is known about each UWB anchor before it is located: its name, its height and its storey.

The solver needs each anchor's height (the localisation is 2.5-D). Heights come from, in
order of precedence:

1. ``anchor_heights``: a mapping ``{anchor_id: z}``;
2. ``anchors``: the anchor list in the simulator's format (a YAML file, or the list itself),
   entries ``{id, name, x, y, z}``. Only ``id``, ``name`` and ``z`` are read: ``x`` and ``y``
   are the ground truth the solver must find on its own, and are deliberately ignored;
3. ``default_z`` for any other anchor heard (None: such anchors cannot be located).

Storeys: an entry of ``anchors`` may name its ``storey`` (the storey's name, as /semantic_map
gives it); without one it is on the storey the stack starts on, so anchor files of a single floor
keep working. Only the anchors of the active storey are located (:meth:`AnchorTable.on_storey`): a
range through a floor slab from an anchor upstairs would fit a point on this floor. An anchor
configured by ``anchor_heights`` alone, or heard without being configured, is on the storey it is
heard on.
"""
from dataclasses import dataclass
import math
from typing import Dict, Optional

import yaml


@dataclass(frozen=True)
class AnchorInfo:
    id: str
    name: str  #: equipment name to register ("" -> the id)
    z: float  #: height of the anchor above the floor, m
    #: the storey it is on: "" = the one the stack starts on (an anchor file's entry without one),
    #: None = the storey it is heard on (its height alone configured)
    storey: Optional[str] = None


def _height(value, what):
    try:
        z = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{what}: height must be a number of metres, got {value!r}") from None
    if not math.isfinite(z):
        raise ValueError(f"{what}: height must be finite, got {value!r}")
    return z


def parse_anchor_list(entries, source="anchors"):
    """{id: AnchorInfo} from a list of {id, name, x, y, z, storey} mappings (or {"anchors": [...]});
    ValueError for an id on two storeys (ids name equipment building-wide)."""
    if isinstance(entries, dict) and "anchors" in entries:
        entries = entries["anchors"]
    if not isinstance(entries, list):
        raise ValueError(f"{source}: expected a list of anchors {{id, name, x, y, z}}, got {type(entries).__name__}")
    anchors = {}
    for k, entry in enumerate(entries):
        if not isinstance(entry, dict) or "id" not in entry or "z" not in entry:
            raise ValueError(f"{source}: anchor {k} must be a mapping with at least 'id' and 'z', got {entry!r}")
        anchor_id = str(entry["id"]).strip()
        if not anchor_id:
            raise ValueError(f"{source}: anchor {k} has an empty id")
        storey = entry.get("storey")
        if storey is not None and not isinstance(storey, str):
            raise ValueError(f"{source}: anchor {anchor_id}: storey must be a storey name, got {storey!r}")
        storey = (storey or "").strip()  # none given: the start storey
        if anchor_id in anchors and anchors[anchor_id].storey != storey:
            raise ValueError(f"{source}: anchor {anchor_id} is listed on storeys "
                             f"{anchors[anchor_id].storey or '(start)'} and {storey or '(start)'}: an id names one "
                             "anchor of the building")
        anchors[anchor_id] = AnchorInfo(anchor_id, str(entry.get("name") or ""),
                                        _height(entry["z"], f"{source}: anchor {anchor_id}"), storey)
    return anchors


def load_anchor_file(path):
    """{id: AnchorInfo} from a YAML anchor file in the simulator's format."""
    try:
        with open(path) as f:
            data = yaml.safe_load(f)
    except OSError as exc:
        raise ValueError(f"{path}: cannot read anchor file ({exc.strerror})") from None
    except yaml.YAMLError as exc:
        raise ValueError(f"{path}: not valid YAML ({exc})") from None
    return parse_anchor_list(data, path)


class AnchorTable:
    """Name and height of every anchor, with a default height for anchors not listed."""

    def __init__(self, anchors: Dict[str, AnchorInfo], default_z: Optional[float] = None):
        self.anchors = dict(anchors)
        self.default_z = None if default_z is None else _height(default_z, "default anchor height")

    @classmethod
    def from_params(cls, anchor_heights=None, anchors=None, default_z=None):
        """Build from the locator's parameters (see the module docstring); ValueError if bad."""
        table = {}
        if anchors:
            table.update(load_anchor_file(anchors) if isinstance(anchors, str) else parse_anchor_list(anchors))
        if anchor_heights:
            if not isinstance(anchor_heights, dict):
                raise ValueError(f"anchor_heights must be a mapping {{anchor_id: z}}, got {anchor_heights!r}")
            for anchor_id, z in anchor_heights.items():
                anchor_id = str(anchor_id)
                known = table.get(anchor_id)  # a height alone: on the storey it is heard on
                z = _height(z, f"anchor_heights[{anchor_id}]")
                table[anchor_id] = AnchorInfo(anchor_id, known.name if known else "", z, known.storey if known else None)
        return cls(table, default_z)

    def height(self, anchor_id):
        """(z, known): the anchor's height and whether it was configured (False: the default).
        Raises KeyError when neither is available."""
        if anchor_id in self.anchors:
            return self.anchors[anchor_id].z, True
        if self.default_z is None:
            raise KeyError(f"no height configured for anchor {anchor_id} and no default_anchor_z")
        return self.default_z, False

    def name(self, anchor_id):
        info = self.anchors.get(anchor_id)
        return info.name if info and info.name else anchor_id

    def on_storey(self, anchor_id, storey, start_storey):
        """Whether ``anchor_id`` is on ``storey``, the active one (None: not known yet: the stack
        is on its start storey), ``start_storey`` the one the stack started on (None: not known
        yet). An anchor not configured is on the storey it is heard on."""
        info = self.anchors.get(anchor_id)
        if info is None or info.storey is None or (not info.storey and storey is None):
            return True
        return (info.storey or start_storey) == storey
