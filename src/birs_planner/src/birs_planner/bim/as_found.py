"""The as-found IFC: a copy of the source IFC with what the robot found written into it.

Written with ``ifcopenshell.api`` into a new file (the source is never modified), for IFC2X3
and IFC4 sources alike:

* each located equipment item becomes an ``IfcBuildingElementProxy`` (no geometry: a BIM tool
  shows it at its placement) placed at the estimate, contained in its storey and referenced by
  its IfcSpace, with ``Pset_BIRS``: UwbId, EstimatedAt, ErrorEstimate (m, the largest standard
  deviation, as everywhere: birs_planner.model.equipment), and what a re-import needs to give the same
  item back (Name, HeightAboveFloor, CovarianceXY, RangeCount, PositionSource);
* each IfcSpace gets ``Pset_BIRS.LastScanDate`` and, once measured, ``ScanCoverage`` (the
  fraction of its floor the lidar observed), and its hazard level and activity, from the database;
* each map change becomes an ``IfcBuildingElementProxy`` at the change's centre with
  ``Pset_BIRS_Change``: ChangeId, Kind, SizeX, SizeY (m), Cells, DetectedAt, LastSeenAt.

``bim.read`` of the result gives the same equipment, scan dates and changes back
(:mod:`birs_planner.bim.ifc` reads these property sets).
"""
import math
import os

import numpy as np

from birs_planner import bim
from birs_planner.common.atomic_file import write_bytes
from birs_planner.model.equipment import has_covariance, uncertainty_m

EQUIPMENT_PSET = "Pset_BIRS"
CHANGE_PSET = "Pset_BIRS_Change"
APPLICATION = ("BIRS", "BIM-Informed Robot Supervision", "1.0")


def source_ifc(building, ifc_path=None):
    """The source IFC to copy: ``ifc_path``, else the one the database was made from; a clear
    BuildingError when there is none."""
    if not (ifc_path or building.source):
        raise bim.BuildingError("the as-found IFC needs the source IFC: the database names none (give --ifc)")
    if ifc_path:
        path = ifc_path
        if not os.path.isfile(path):
            raise bim.BuildingError(f"the as-found IFC needs the source IFC, {path}: no such file (give --ifc)")
    else:
        from birs_planner.bim import source
        try:
            path = source.locate(building)  # also a copy moved with the database, checked by content
        except bim.BuildingError as exc:
            raise bim.BuildingError(f"the as-found IFC needs the source IFC: {exc} (give --ifc)") from None
    if bim.is_database(path):
        if ifc_path:
            raise bim.BuildingError(f"{path}: a BIRS database, not an IFC: the as-found IFC copies the source IFC")
        # a database read back names itself when it was not made from an IFC
        raise bim.BuildingError("the as-found IFC needs the source IFC: the database names none (give --ifc)")
    return path


def _owner(model):
    """Callbacks for the OwnerHistory IFC2X3 requires on every new rooted entity (IFC4 makes it
    optional; ifcopenshell.api adds one when these are set)."""
    import ifcopenshell.api.owner
    person = ifcopenshell.api.owner.add_person(model, identification="BIRS", family_name="Robot", given_name="BIRS")
    organisation = ifcopenshell.api.owner.add_organisation(model, identification="BIRS", name="BIRS")
    user = ifcopenshell.api.owner.add_person_and_organisation(model, person=person, organisation=organisation)
    ident, name, version = APPLICATION
    application = ifcopenshell.api.owner.add_application(model, application_developer=organisation,
                                                         version=version, application_full_name=name,
                                                         application_identifier=ident)
    return (lambda _f: user), (lambda _f: application)


def _storey_entity(model, building, storey_name):
    level = building.storey(storey_name) if storey_name else None
    if level is None:
        return None, 0.0
    try:
        entity = model.by_guid(level.id)
    except RuntimeError:
        entity = next((s for s in model.by_type("IfcBuildingStorey") if (s.Name or s.LongName) == level.name), None)
    return entity, level.elevation


def _space(model, room):
    try:
        return model.by_guid(room.id) if room is not None else None
    except RuntimeError:
        return None


def _proxy(model, name, x, y, z, storey, space):
    import ifcopenshell.api.geometry
    import ifcopenshell.api.root
    import ifcopenshell.api.spatial
    proxy = ifcopenshell.api.root.create_entity(model, ifc_class="IfcBuildingElementProxy", name=name)
    matrix = np.eye(4)
    matrix[:3, 3] = (x, y, z)
    ifcopenshell.api.geometry.edit_object_placement(model, product=proxy, matrix=matrix, is_si=True)
    if storey is not None:
        ifcopenshell.api.spatial.assign_container(model, products=[proxy], relating_structure=storey)
    if space is not None:
        ifcopenshell.api.spatial.reference_structure(model, products=[proxy], relating_structure=space)
    return proxy


def _set_pset(model, product, name, properties):
    import ifcopenshell.api.pset
    import ifcopenshell.util.element as ue
    existing = ue.get_pset(product, name)  # a space's Pset_BIRS from the source model is edited, not doubled
    pset = model.by_id(existing["id"]) if existing else ifcopenshell.api.pset.add_pset(model, product=product,
                                                                                    name=name)
    ifcopenshell.api.pset.edit_pset(model, pset=pset, properties={k: v for k, v in properties.items()
                                                                   if v is not None})


def build_as_found(building, ifc_path=None, now=None):
    """The ifcopenshell model: ``building``'s source IFC with its findings and scan dates.
    ``now`` (the stack's clock; default the wall clock) dates the owner histories it adds."""
    import ifcopenshell
    import ifcopenshell.api.owner
    path = source_ifc(building, ifc_path)
    try:
        model = ifcopenshell.open(path)
    except Exception as exc:
        raise bim.BuildingError(f"{path}: cannot open the source IFC ({exc})") from None
    owner = ifcopenshell.api.owner.settings
    saved = (owner.get_user, owner.get_application)
    owner.get_user, owner.get_application = _owner(model)
    before = {h.id() for h in model.by_type("IfcOwnerHistory")}
    try:
        active = building.storey_name()
        for room in building.rooms:
            space = _space(model, room)
            if space is None:
                continue
            _set_pset(model, space, EQUIPMENT_PSET, {
                "LastScanDate": bim.format_time(room.last_scan) if room.last_scan else None,
                "ScanCoverage": float(room.coverage) if room.coverage is not None else None,
                "HazardLevel": room.hazard_level,
                "ConstructionActivity": room.construction_activity or None})
        for item in building.equipment:
            x, y, z = item.position
            room = building.room_by_id(item.room_id) if item.room_id else None
            room = room or building.room_at(x, y, active)
            storey, floor = _storey_entity(model, building, room.storey if room is not None else active)
            proxy = _proxy(model, item.name or item.id, x, y, floor + z, storey, _space(model, room))
            sd = uncertainty_m(item.covariance_xy) if has_covariance(item.covariance_xy) else 0.0
            _set_pset(model, proxy, EQUIPMENT_PSET, {
                "UwbId": item.id, "Name": item.name,
                "EstimatedAt": bim.format_time(item.stamp) if item.stamp else None,
                "ErrorEstimate": float(sd) if math.isfinite(sd) else None,
                "HeightAboveFloor": float(z), "CovarianceXY": " ".join(repr(float(v)) for v in item.covariance_xy),
                "RangeCount": int(item.n_ranges), "PositionSource": item.source})
        for change in building.changes:
            (x, y), (w, h) = change.center, change.size
            room = building.room_by_id(change.room_id) if change.room_id else None
            room = room or building.room_at(x, y, active)
            storey, floor = _storey_entity(model, building, room.storey if room is not None else active)
            proxy = _proxy(model, f"BIRS change {change.id}", x, y, floor, storey, _space(model, room))
            _set_pset(model, proxy, CHANGE_PSET, {
                "ChangeId": change.id, "Kind": change.kind, "SizeX": float(w), "SizeY": float(h),
                "Cells": int(change.cells),
                "DetectedAt": bim.format_time(change.first_seen) if change.first_seen else None,
                "LastSeenAt": bim.format_time(change.last_seen) if change.last_seen else None})
    finally:
        owner.get_user, owner.get_application = saved
    if now is not None:  # ifcopenshell stamps them with the wall clock: every date is the stack's
        stamp = int(now.timestamp())
        for history in model.by_type("IfcOwnerHistory"):
            if history.id() not in before:
                history.CreationDate = stamp
                if history.LastModifiedDate is not None:
                    history.LastModifiedDate = stamp
    return model


def write_as_found(building, path, ifc_path=None, now=None):
    """Write the as-found IFC to ``path`` (atomically); returns the ifcopenshell model."""
    model = build_as_found(building, ifc_path, now)
    write_model(model, path)
    return model


def write_model(model, path):
    """Write an ifcopenshell model to ``path`` atomically (a failure leaves no file)."""
    write_bytes(path, model.to_string().encode())
