"""Physical elements of an IFC model (walls, curtain walls, windows, doors, furniture...) ->
:class:`Element`, with their material names and the material class the BIM grid uses."""
import re

from birs_planner.bim.ifc_file import CURRENT
from birs_planner.bim.ifc_findings import birs_finding
from birs_planner.model.elements import Element
from birs_planner.model.transitions import is_lift_name

#: IFC classes kept as physical elements (subtypes included), with their category.
ELEMENT_CLASSES = (
    ("IfcCurtainWall", "curtain_wall"),
    ("IfcWall", "wall"),
    ("IfcPlate", "other"),
    ("IfcMember", "other"),
    ("IfcWindow", "window"),
    ("IfcDoor", "door"),
    ("IfcColumn", "column"),
    ("IfcFurnishingElement", "furniture"),
    ("IfcBuildingElementProxy", "other"),
    ("IfcRailing", "other"),
    ("IfcStair", "other"),
    ("IfcStairFlight", "other"),
    ("IfcRamp", "other"),
    ("IfcRampFlight", "other"),
    ("IfcTransportElement", "lift"),
)
#: Classes kept only when their name says lift (Revit exports a lift as "M_Elevator-Hydraulic", an
#: IfcFlowTerminal; ArchiCAD as a proxy): model.transitions finds the lifts among them.
LIFT_NAMED_CLASSES = ("IfcFlowTerminal", "IfcBuildingElementProxy")

# Word starts only: "Fiberglass Batt" is insulation, not a glass wall.
_GLASS = re.compile(r"\b(glass|glaz|verre|vitr|glas\b)", re.IGNORECASE)
_CONCRETE = re.compile(r"concrete|b[eé]ton|masonry|ma[cç]onnerie|brick|block|cmu|stone|ziegel|mauer|"
                       r"kalksand|porenbeton|leichtbeton|stahlbeton|cement", re.IGNORECASE)
_DRYWALL = re.compile(r"gypsum|drywall|plaster|gyp|gips|placo|stud|partition|metal stud", re.IGNORECASE)


def material_class_of(category, materials):
    """Material class for the BIM grid from the element category and its material names."""
    if category in ("curtain_wall", "window"):
        return "glass"
    if category == "door":
        return "door"
    if category == "furniture":
        return "furniture"
    text = " ".join(materials)
    if _GLASS.search(text):
        return "glass"
    if _CONCRETE.search(text):
        return "concrete"
    if _DRYWALL.search(text):
        return "drywall"
    return "other"


def materials_of(element):
    import ifcopenshell.util.element as ue
    try:
        mats = ue.get_materials(element, should_inherit=True)
    except Exception:
        mats = []
    names = []
    for m in mats:
        name = (getattr(m, "Name", None) or getattr(m, "Category", None) or "").strip()
        if name and name not in names:
            names.append(name)
    return names


def element_products(model):
    """[(product, category)] of the ELEMENT_CLASSES the model holds, each once."""
    products = []
    seen = set()
    for ifc_class, category in ELEMENT_CLASSES:
        try:
            found = model.by_type(ifc_class)
        except RuntimeError:  # class not in this schema
            continue
        for p in found:
            if p.id() not in seen:
                seen.add(p.id())
                if not birs_finding(p):  # what an as-found IFC adds is site knowledge, not a building element
                    products.append((p, category))
    for ifc_class in LIFT_NAMED_CLASSES:
        try:
            found = model.by_type(ifc_class)
        except RuntimeError:
            continue
        for p in found:
            if is_lift_name(getattr(p, "Name", "") or ""):
                if p.id() not in seen:
                    seen.add(p.id())
                    products.append((p, "lift"))
                else:  # a proxy kept as "other" above
                    products = [(q, "lift" if q.id() == p.id() else c) for q, c in products]
    return products


def read_elements(building, products, meshes, storey_of):
    """Append an :class:`Element` to ``building`` for every (product, category)."""
    import ifcopenshell.util.element as ue
    for product, category in products:
        CURRENT.entity = product
        materials = materials_of(product)
        parent = ue.get_aggregate(product)
        parent_id = parent.GlobalId if parent is not None and parent.is_a("IfcElement") else ""
        if product.is_a("IfcPlate") or product.is_a("IfcWall"):
            in_curtain_wall = parent is not None and parent.is_a("IfcCurtainWall")
            if _GLASS.search(" ".join(materials)) or (product.is_a("IfcPlate") and in_curtain_wall):
                category = "curtain_wall"
        building.elements.append(Element(
            id=product.GlobalId, name=product.Name or "", ifc_class=product.is_a(), category=category,
            material_class=material_class_of(category, materials), materials=materials,
            storey=storey_of(product), parent_id=parent_id, mesh=meshes.get(product.GlobalId)))
