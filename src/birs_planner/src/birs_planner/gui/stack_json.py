"""The page's JSON of the stack's messages, without ROS: the building of a birs_msgs/GetBuilding
response (rooms, doors, passages, lifts and stairs, equipment, map changes) and a
birs_msgs/LiftRequest. The messages are read by attribute (the node hands them over as they came)."""
from birs_planner import bim
from birs_planner.model import equipment


def xy(p):
    return [p.x, p.y]


def room_to_json(r):
    return {"id": r.id, "name": r.name, "long_name": r.long_name, "label": r.long_name or r.name,
            "storey": r.storey, "center": xy(r.center), "area_m2": r.area_m2,
            "footprint": [xy(p) for p in r.footprint.points], "wall_materials": list(r.wall_materials),
            "has_curtain_wall": r.has_curtain_wall, "last_scan": r.last_scan, "hazard_level": r.hazard_level,
            "construction_activity": r.construction_activity, "equipment_ids": list(r.equipment_ids),
            "coverage": r.coverage if r.coverage >= 0 else None}


def door_to_json(d):
    return {"id": d.id, "name": d.name, "storey": d.storey, "center": xy(d.center), "width": d.width,
            "back_room_id": d.back_room_id, "swing_room_id": d.swing_room_id, "has_swing": d.has_swing}


def passage_to_json(p):
    return {"id": p.id, "name": p.name, "kind": p.kind, "storey": p.storey, "center": xy(p.center),
            "normal": xy(p.normal), "width": p.width, "room_a": p.room_a_id, "room_b": p.room_b_id}


def transition_to_json(t):
    """A lift, stair or ramp (birs_msgs/Transition): drawn on each storey it serves."""
    return {"id": t.id, "name": t.name, "kind": t.kind, "position": xy(t.position), "storeys": list(t.storeys),
            "passable": bool(t.passable), "source": t.source}


def equipment_to_json(q):
    sd = equipment.uncertainty_m(q.covariance_xy) if equipment.has_covariance(q.covariance_xy) else None
    return {"id": q.id, "name": q.name, "room_id": q.room_id, "position": xy(q.position), "source": q.source,
            "n_ranges": q.n_ranges, "quality": equipment.quality(q.covariance_xy),
            "sd_m": round(sd, 3) if sd is not None and sd != float("inf") else None}


def change_to_json(c):
    kind = bim.CHANGE_KINDS[c.kind] if c.kind < len(bim.CHANGE_KINDS) else str(c.kind)
    return {"id": c.id, "kind": kind, "center": xy(c.center), "size": [c.size.x, c.size.y], "room_id": c.room_id,
            "cells": c.cells}


def building_to_json(r):
    """The page's building (gui.api.Backend.building) of a GetBuilding response."""
    return {"name": r.name, "source": r.source, "storeys": list(r.storeys), "active_storey": r.active_storey,
            "rooms": [room_to_json(room) for room in r.rooms], "doors": [door_to_json(d) for d in r.doors],
            "passages": [passage_to_json(p) for p in r.passages],
            "transitions": [transition_to_json(t) for t in r.transitions],
            "equipment": [equipment_to_json(q) for q in r.equipment], "changes": [change_to_json(c) for c in r.changes]}


def lift_request_to_json(m):
    """A birs_msgs/LiftRequest (gui.storey_panel.LiftRequests.update takes it)."""
    return {"robot": m.robot, "lift": m.lift, "lift_name": m.lift_name or m.lift, "from_storey": m.from_storey,
            "to_storey": m.to_storey, "position": xy(m.position), "active": bool(m.active), "message": m.message}
