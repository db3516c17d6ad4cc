"""What an as-found IFC adds (birs_planner.bim.as_found): equipment items and map changes,
IfcBuildingElementProxy with a BIRS property set."""
import numpy as np

from birs_planner.bim.ifc_file import CURRENT
from birs_planner.bim.ifc_geometry import placement_matrix
from birs_planner.model.building import BuildingError
from birs_planner.model.elements import Equipment, MapChange, parse_time

#: property sets of what birs_export's as-found IFC adds (birs_planner.bim.as_found)
FINDING_PSETS = ("Pset_BIRS", "Pset_BIRS_Change")


def birs_finding(product):
    """The as-found property set of ``product`` ("Pset_BIRS" with a UwbId: a located item;
    "Pset_BIRS_Change": a map change) as (name, properties), or None."""
    import ifcopenshell.util.element as ue
    if not product.is_a("IfcBuildingElementProxy"):
        return None
    change = ue.get_pset(product, "Pset_BIRS_Change")
    if change:
        return "Pset_BIRS_Change", change
    item = ue.get_pset(product, "Pset_BIRS")
    return ("Pset_BIRS", item) if item and item.get("UwbId") else None


def _referencing_space(product):
    for rel in getattr(product, "ReferencedInStructures", None) or ():
        if rel.RelatingStructure is not None and rel.RelatingStructure.is_a("IfcSpace"):
            return rel.RelatingStructure.GlobalId
    return ""


def read_findings(building, model, path, scale, storey_of):
    """Equipment items and map changes an as-found IFC holds (see birs_planner.bim.as_found)."""

    def number(props, key, label, default=0.0):
        value = props.get(key, default)
        if not isinstance(value, (int, float)) or not np.isfinite(value):
            raise BuildingError(f"{path}: {label}: {key}: expected a number, got {value!r}")
        return float(value)

    def time(props, key, label):
        raw = props.get(key)
        if raw in (None, ""):
            return None
        try:
            return parse_time(raw, key)
        except ValueError:
            raise BuildingError(f"{path}: {label}: {key}: expected an ISO date and time, got {raw!r}") from None
    for product in model.by_type("IfcBuildingElementProxy"):
        found = birs_finding(product)
        if found is None:
            continue
        CURRENT.entity = product
        pset, props = found
        label = f"IfcBuildingElementProxy #{product.id()} {product.Name or ''}".rstrip() + f" {pset}"
        matrix = placement_matrix(product, scale)
        x, y, z = (matrix[:3, 3] if matrix is not None else (0.0, 0.0, 0.0))
        level = building.storey(storey_of(product)) if storey_of(product) else None
        floor = level.elevation if level is not None else 0.0
        if pset == "Pset_BIRS_Change":
            kind = str(props.get("Kind") or "")
            if kind not in ("new_obstacle", "missing_element"):
                raise BuildingError(f"{path}: {label}: Kind: expected new_obstacle or missing_element, got {kind!r}")
            building.changes.append(MapChange(
                id=str(props.get("ChangeId") or product.GlobalId), kind=kind, center=(float(x), float(y)),
                size=(number(props, "SizeX", label), number(props, "SizeY", label)),
                room_id=_referencing_space(product), cells=int(number(props, "Cells", label)),
                first_seen=time(props, "DetectedAt", label), last_seen=time(props, "LastSeenAt", label)))
        else:
            covariance = str(props.get("CovarianceXY") or "").split()
            try:
                covariance = tuple(float(v) for v in covariance) if covariance else (0.0, 0.0, 0.0, 0.0)
            except ValueError:
                covariance = ()
            if len(covariance) != 4:
                raise BuildingError(f"{path}: {label}: CovarianceXY: expected 4 numbers, got {props.get('CovarianceXY')!r}")
            building.equipment.append(Equipment(
                id=str(props["UwbId"]), name=str(props["Name"] if "Name" in props else product.Name or ""),
                position=(float(x), float(y), number(props, "HeightAboveFloor", label, float(z) - floor)),
                room_id=_referencing_space(product), covariance_xy=covariance,
                n_ranges=int(number(props, "RangeCount", label)), source=str(props.get("PositionSource") or "ifc"),
                stamp=time(props, "EstimatedAt", label)))
    CURRENT.entity = None

