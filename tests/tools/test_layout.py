"""The code's layout (issue 35): no import circle, no import from a lower layer of birs_planner
to a higher one, ROS only in nodes and the packages' ros/ sub-packages, modules and nodes of a
readable size.

Read from the sources with ``ast`` (every import, also those inside functions), so it needs
neither ROS nor the packages' dependencies."""
import ast
import pathlib

import networkx as nx
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
PACKAGES = ("birs_planner", "semantic_amcl", "bim_map_merge", "uwb_equipment", "jackal_sim2d")
#: birs_planner's sub-packages, lowest first: a module imports from its own layer or lower ones.
#: Top-level modules (cli) are above all of them.
LAYERS = ("common", "model", "grid", "bim", "planning", "navigation", "reporting", "gui", "ros")
#: Which other packages a package may import (the stack's own layering: birs_planner is the base).
MAY_IMPORT = {"birs_planner": set(), "semantic_amcl": {"birs_planner"}, "bim_map_merge": {"birs_planner"},
              "uwb_equipment": {"birs_planner"}, "jackal_sim2d": {"birs_planner"}}
MAX_MODULE_LINES = 650  # "about 600"
MAX_NODE_LINES = 330  # "about 300": within 10 %


def library_modules():
    """{dotted name: path} of every library module of the workspace."""
    out = {}
    for pkg in PACKAGES:
        base = ROOT / "src" / pkg / "src"
        for path in sorted((base / pkg).rglob("*.py")):
            parts = list(path.relative_to(base).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = path
    return out


def node_files():
    return sorted(p for pkg in PACKAGES for p in (ROOT / "src" / pkg / "nodes").glob("*") if p.is_file())


def imports_of(path, module):
    """Dotted names imported by the file (relative imports resolved against ``module``)."""
    tree = ast.parse(path.read_text(), str(path))
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    names = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[:len(package.split(".")) - (node.level - 1)]
                base = ".".join(up + ([base] if base else []))
            names.append(base)
            names += [f"{base}.{a.name}" for a in node.names]  # "from pkg import module"
    return names


@pytest.fixture(scope="module")
def graph():
    modules = library_modules()
    g = nx.DiGraph()
    g.add_nodes_from(modules)
    for name, path in modules.items():
        for target in imports_of(path, name):
            if target in modules and target != name and not name.startswith(target + "."):
                g.add_edge(name, target)  # a package's own __init__ is not an edge of its modules
    return g


def layer(module):
    parts = module.split(".")
    if parts[0] != "birs_planner" or len(parts) == 1:
        return None
    return LAYERS.index(parts[1]) if parts[1] in LAYERS else len(LAYERS)


def test_no_import_circle(graph):
    cycles = list(nx.simple_cycles(graph))
    assert not cycles, "import circles: " + "; ".join(" -> ".join(c + [c[0]]) for c in cycles[:5])


def test_birs_planner_imports_only_downwards(graph):
    assert set(LAYERS) <= {m.split(".")[1] for m in graph if m.startswith("birs_planner.")}, "a layer is missing"
    upward = [f"{a} -> {b}" for a, b in graph.edges
              if layer(a) is not None and layer(b) is not None and layer(b) > layer(a)]
    assert not upward, "imports from a lower layer to a higher one: " + ", ".join(upward)


def test_packages_import_only_what_they_build_on(graph):
    wrong = [f"{a} -> {b}" for a, b in graph.edges
             if a.split(".")[0] != b.split(".")[0] and b.split(".")[0] not in MAY_IMPORT[a.split(".")[0]]]
    assert not wrong, ", ".join(wrong)


def test_only_nodes_and_ros_subpackages_import_rospy():
    # a package's ros/ sub-package holds the ROS wiring its node shares or that is too long for
    # the node (birs_planner.ros, bim_map_merge.ros); everything else is unit-testable without ROS
    offenders = [name for name, path in library_modules().items()
                 if name.split(".")[1:2] != ["ros"]
                 and any(i == "rospy" or i.startswith(("rospy.", "tf2_ros", "actionlib")) for i in imports_of(path, name))]
    assert not offenders, "library modules importing ROS: " + ", ".join(offenders)


def test_modules_and_nodes_stay_readable():
    long_modules = {name: n for name, path in library_modules().items()
                    if (n := len(path.read_text().splitlines())) > MAX_MODULE_LINES}
    long_nodes = {str(p.relative_to(ROOT)): n for p in node_files() if (n := len(p.read_text().splitlines())) > MAX_NODE_LINES}
    assert not long_modules, f"modules over {MAX_MODULE_LINES} lines: {long_modules}"
    assert not long_nodes, f"node files over {MAX_NODE_LINES} lines (move what they decide into the library): {long_nodes}"


def test_the_checks_see_an_upward_import_and_a_circle():
    # the graph above must be able to fail: a planning module importing the gui is upward,
    # and two modules importing each other are a circle
    assert layer("birs_planner.gui.operator_gui") > layer("birs_planner.planning.planner")
    g = nx.DiGraph([("a", "b"), ("b", "a")])
    assert list(nx.simple_cycles(g))
    name = "birs_planner.planning.store"
    assert "birs_planner.planning.planner" in imports_of(library_modules()[name], name)
