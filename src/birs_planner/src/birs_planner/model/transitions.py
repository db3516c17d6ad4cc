"""Storey transitions of a building model: lifts, stairs and ramps (issue 37, first part), found
in the model itself, so that a database and its source IFC give the same ones.

**Lifts.** An element of category "lift" (IfcTransportElement; an IfcFlowTerminal or proxy named
as a lift, bim.ifc_elements), or an element or a space whose name says lift
(elevator, elev, lift, Aufzug, ascenseur, hoist; Revit and ArchiCAD export lifts as generic
elements or spaces), but not the lift's machine or equipment room ("123 ELEV EQ RM"). Candidates
closer than ``SAME_LIFT_M`` are one lift. A lift serves the storeys with rooms that its elements' geometry
spans, its own storey and every
other storey (with rooms) that has a lift candidate within ``SAME_LIFT_M`` of it or a room
containing its spot: a lift joins the same (x, y) on each storey it serves. A hoist that is not in
the model, or a lift the model gets wrong, is declared in a site file (bim.site_file).

**Landings.** A lift lands on each storey it serves in the room at its spot or, where its shaft is
no room of that storey (Revit models the lift's space on one storey only), the nearest room
within ``LANDING_M`` of the spot (:func:`landing_room`); the car's footprint (``half_size``) is free
floor on the grid of every storey it serves (grid.rasterize).

**Stairs** (IfcStair, IfcStairFlight) are never passable for a wheeled robot. **Ramps** (IfcRamp,
IfcRampFlight) are when their slope (rise over run of their geometry's bounding box) is within
``max_ramp_slope``. Both join the storey they stand on and the next one up when their top reaches
that storey's elevation (within ``LEVEL_TOLERANCE_M``).
"""
from dataclasses import dataclass, field
import math
import re
from typing import List, Optional, Tuple

#: Whole words, where "_" and digits separate words too ("M_Elevator-Hydraulic", "124 ELEV").
LIFT_NAME = re.compile(r"(?<![a-z])(elev|elevators?|lifts?|aufzug|aufz[uü]ge|ascenseurs?|hoists?|monte[- ]charge)"
                       r"(?![a-z])", re.IGNORECASE)
#: Rooms and elements that belong to a lift but are not its car or shaft.
NOT_A_LIFT = re.compile(r"(?<![a-z])(eq|equip[a-z]*|mach[a-z]*|motor|control|lobby|vestibule|pit)(?![a-z])",
                        re.IGNORECASE)
SAME_LIFT_M = 2.0
#: m from the lift's spot to the room it opens on, where its shaft is no room of a storey
LANDING_M = 2.0
#: half the side of a car (m) when nothing gives its size (a site file's hoist)
DEFAULT_CAR_HALF_SIZE = 0.8
LEVEL_TOLERANCE_M = 0.5
STAIR_CLASSES = ("IfcStair", "IfcStairFlight")
RAMP_CLASSES = ("IfcRamp", "IfcRampFlight")
#: 1:12, the usual limit of an accessible ramp; a Jackal climbs more, a loaded one less.
DEFAULT_MAX_RAMP_SLOPE = 1.0 / 12.0
TRANSITION_KINDS = ("lift", "stair", "ramp")


@dataclass
class Transition:
    id: str
    name: str
    kind: str  #: one of TRANSITION_KINDS
    position: Tuple[float, float]  #: where it joins each storey it serves (map frame)
    storeys: List[str] = field(default_factory=list)  #: the storeys it serves, lowest first
    source: str = ""  #: what it was found from ("IfcTransportElement", "space 124 ELEV", "site file", ...)
    passable: bool = True  #: can the robot use it (a stair never; a ramp within the slope limit)
    slope: Optional[float] = None  #: ramps: rise over run
    half_size: Tuple[float, float] = (DEFAULT_CAR_HALF_SIZE, DEFAULT_CAR_HALF_SIZE)  #: lifts: the car's half extents (m)

    def joins(self, a, b):
        return a != b and a in self.storeys and b in self.storeys


def landing_room(building, transition, storey):
    """The room of ``storey`` the transition opens on: the one at its spot, else the nearest one
    whose footprint is within LANDING_M of it (None when there is none)."""
    return building.room_or_nearest(transition.position[0], transition.position[1], storey, LANDING_M)


def is_lift_name(text):
    return bool(LIFT_NAME.search(text or "")) and not NOT_A_LIFT.search(text or "")


def _bbox(mesh):
    v = mesh.vertices
    return v[:, 0].min(), v[:, 0].max(), v[:, 1].min(), v[:, 1].max(), v[:, 2].min(), v[:, 2].max()


def find_transitions(building, max_ramp_slope=DEFAULT_MAX_RAMP_SLOPE):
    """The lifts, stairs and ramps of ``building`` (see the module docstring), lifts first."""
    return _lifts(building) + _climbs(building, max_ramp_slope)


def storeys_bottom_up(building):
    """The building's storeys (model Storey), lowest first."""
    return sorted(building.storeys, key=lambda s: s.elevation)


def _lifts(building):
    candidates = []  # (storey, x, y, name, source, half size)
    levels = storeys_bottom_up(building)
    for e in building.elements:
        if e.mesh is None or not (e.category == "lift" or is_lift_name(e.name)):
            continue
        x0, x1, y0, y1, z0, z1 = _bbox(e.mesh)
        # a car or machine modelled over its travel serves every storey it spans
        spanned = [s.name for s in levels if z0 - LEVEL_TOLERANCE_M <= s.elevation <= z1 - LEVEL_TOLERANCE_M]
        for storey in dict.fromkeys([e.storey] + spanned):
            candidates.append((storey, (x0 + x1) / 2, (y0 + y1) / 2, e.name or e.id, f"{e.ifc_class} {e.name}",
                               ((x1 - x0) / 2, (y1 - y0) / 2)))
    for r in building.rooms:
        if is_lift_name(r.name) or is_lift_name(r.long_name):
            xs, ys = [p[0] for p in r.footprint], [p[1] for p in r.footprint]
            candidates.append((r.storey, r.center[0], r.center[1], r.label, f"space {r.name} {r.long_name}".strip(),
                               ((max(xs) - min(xs)) / 2, (max(ys) - min(ys)) / 2)))
    lifts = []
    for storey, x, y, name, source, half in candidates:
        same = next((t for t in lifts if math.hypot(t.position[0] - x, t.position[1] - y) < SAME_LIFT_M), None)
        if same is None:
            lifts.append(Transition(id=f"lift{len(lifts) + 1}", name=name, kind="lift", position=(x, y),
                                    storeys=[storey] if storey else [], source=source,
                                    half_size=(min(half[0], SAME_LIFT_M), min(half[1], SAME_LIFT_M))))
        elif storey and storey not in same.storeys:
            same.storeys.append(storey)
    order = [s.name for s in levels]
    with_rooms = {r.storey for r in building.rooms}
    for t in lifts:
        for name in order:
            if name in with_rooms and name not in t.storeys and building.room_at(*t.position, name) is not None:
                t.storeys.append(name)
        # a storey without rooms (a roof) is nowhere the robot could go
        t.storeys = sorted((s for s in t.storeys if s in with_rooms), key=lambda s: order.index(s) if s in order else len(order))
    return [t for t in lifts if len(t.storeys) >= 2] + [
        Transition(t.id, t.name, t.kind, t.position, t.storeys, t.source + " (serves one storey only: ignored)",
                   passable=False, half_size=t.half_size) for t in lifts if len(t.storeys) < 2]


def _climbs(building, max_ramp_slope):
    """Stairs and ramps: IfcStair/IfcRamp with their flights' geometry when they have none."""
    order = storeys_bottom_up(building)
    by_parent = {}
    for e in building.elements:
        if e.ifc_class in ("IfcStairFlight", "IfcRampFlight") and e.parent_id and e.mesh is not None:
            by_parent.setdefault(e.parent_id, []).append(e)
    out = []
    for e in building.elements:
        if e.ifc_class not in ("IfcStair", "IfcRamp") and not (
                e.ifc_class in ("IfcStairFlight", "IfcRampFlight") and not e.parent_id):
            continue
        meshes = [e.mesh] if e.mesh is not None else [f.mesh for f in by_parent.get(e.id, [])]
        if not meshes:
            continue
        boxes = [_bbox(m) for m in meshes]
        x0, x1 = min(b[0] for b in boxes), max(b[1] for b in boxes)
        y0, y1 = min(b[2] for b in boxes), max(b[3] for b in boxes)
        z0, z1 = min(b[4] for b in boxes), max(b[5] for b in boxes)
        served = [s.name for s in order if z0 - LEVEL_TOLERANCE_M <= s.elevation <= z1 + LEVEL_TOLERANCE_M]
        if e.storey and e.storey not in served:
            served.insert(0, e.storey)
        ramp = e.ifc_class in RAMP_CLASSES
        slope = (z1 - z0) / max(x1 - x0, y1 - y0, 1e-6) if ramp else None
        out.append(Transition(id=e.id, name=e.name or e.ifc_class, kind="ramp" if ramp else "stair",
                              position=((x0 + x1) / 2, (y0 + y1) / 2), storeys=served, source=e.ifc_class,
                              passable=bool(ramp and slope <= max_ramp_slope), slope=slope))
    return out


def transitions_by_storey_pair(transitions):
    """{(lower storey, upper storey): [transition]} over consecutive storeys each one serves."""
    out = {}
    for t in transitions:
        for a, b in zip(t.storeys, t.storeys[1:]):
            out.setdefault((a, b), []).append(t)
    return out
