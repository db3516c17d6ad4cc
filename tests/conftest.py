"""Shared pytest fixtures. Unit tests need no ROS master; the core packages are importable
from the source tree even without sourcing devel/setup.bash."""
import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
for pkg_src in sorted((ROOT / "src").glob("*/src")):
    if str(pkg_src) not in sys.path:
        sys.path.insert(0, str(pkg_src))

SHARED = ROOT.parent / "shared"
SAMPLE_IFC = ROOT / "src/birs_planner/data/sample_floor.ifc"
#: The date the sample building's Pset_BIRS scan dates are relative to.
SAMPLE_NOW = "2026-12-01"


def shared_path(*parts):
    """Path under ../shared, or skip the test with a clear message when it is absent."""
    p = SHARED.joinpath(*parts)
    if not p.exists():
        pytest.skip(f"shared data not available: {p} (tests on real data need ../shared beside the repo)")
    return p


@pytest.fixture(scope="session")
def model_cache(tmp_path_factory):
    """A model cache directory shared by this test run (each real IFC is imported once), by every
    pytest-xdist worker too: the cache is safe for readers in several processes at once."""
    base = tmp_path_factory.getbasetemp()
    shared = (base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base) / "model_cache"
    shared.mkdir(exist_ok=True)
    return str(shared)


@pytest.fixture(scope="session")
def shared_ifc(model_cache):
    """``shared_ifc("duplex.ifc")`` -> a fresh Building of that public model (skips without ../shared)."""
    from birs_planner import bim

    def load(name):
        return bim.read(str(shared_path("data", "ifc", name)), cache_dir=model_cache)
    return load


@pytest.fixture(scope="session")
def sample_building():
    from birs_planner import bim
    return bim.read(str(SAMPLE_IFC))


@pytest.fixture
def building(sample_building):
    """A private deep copy of the sample building, free to modify."""
    import copy
    return copy.deepcopy(sample_building)


def run_script(pkg, name, *args, timeout=300):
    """Run one of the project's CLI scripts with the project's Python; returns CompletedProcess."""
    return run_file(ROOT / "src" / pkg / "scripts" / name, *args, timeout=timeout)


def run_file(script, *args, timeout=300):
    """Run a Python script with this interpreter and the source tree on PYTHONPATH."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(p) for p in sorted((ROOT / "src").glob("*/src"))]
                                        + [env.get("PYTHONPATH", "")])
    return subprocess.run([sys.executable, str(script), *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, env=env)
