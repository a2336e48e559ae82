"""The robot model lives in mrm_description: control and the real CAN bridge never import the simulator."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / "src"
# Packages outside mrm_sim that run the simulated plant on purpose (mrm sim / bench, the launch graphs).
SIM_USERS = {"mrm_tools", "mrm_bringup"}


def _sim_imports(py: Path) -> list[tuple[int, bool]]:
    """(line, at module level) of every import of mrm_sim in ``py``."""
    tree = ast.parse(py.read_text(), str(py))
    top = {id(n) for n in tree.body}
    out = []
    for node in ast.walk(tree):
        names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                 else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
        if any(n == "mrm_sim" or n.startswith("mrm_sim.") for n in names):
            out.append((node.lineno, id(node) in top))
    return out


def _outside_sim() -> list[Path]:
    return [p for p in SRC.rglob("*.py") if not p.relative_to(SRC).parts[0] == "mrm_sim"]


def test_no_function_local_import_of_the_simulator_outside_mrm_sim():
    bad = [f"{p.relative_to(SRC)}:{line}" for p in _outside_sim() for line, top in _sim_imports(p) if not top]
    assert not bad, f"function-local imports of mrm_sim (a hidden dependency): {bad}"


def test_only_simulation_users_import_the_simulator():
    def allowed(p: Path) -> bool:
        rel = p.relative_to(SRC).as_posix()
        return rel.split("/")[0] in SIM_USERS or rel in SIM_USERS

    bad = sorted(str(p.relative_to(SRC)) for p in _outside_sim() if _sim_imports(p) and not allowed(p))
    assert not bad, f"import the simulator although they are not simulation: {bad}"


def test_the_hardware_package_never_imports_the_simulator():
    """mrm_hw_bridge (bridge, protocols, transport) has no mrm_sim import and no mrm_sim dependency:
    the emulated modules are mrm_sim's (mrm_sim.module_emulator), using mrm_hw_bridge's protocols."""
    pkg = SRC / "mrm_hw_bridge"
    bad = [f"{p.relative_to(SRC)}:{line}" for p in pkg.rglob("*.py") for line, _ in _sim_imports(p)]
    assert not bad, bad
    assert "<exec_depend>mrm_sim</exec_depend>" not in (pkg / "package.xml").read_text()
    assert "mrm_sim" not in (pkg / "setup.py").read_text()
    sim_xml = (SRC / "mrm_sim" / "package.xml").read_text()
    assert "<exec_depend>mrm_hw_bridge</exec_depend>" in sim_xml
    assert "module_emulator = mrm_sim.nodes.module_emulator:main" in (SRC / "mrm_sim" / "setup.py").read_text()


@pytest.mark.parametrize("module", ["mrm_hw_bridge.nodes.can_bridge", "mrm_control.nodes.joint_controller",
                                    "mrm_control.nodes.intention_estimator", "mrm_control.nodes.recorder"])
def test_real_graph_nodes_load_without_the_simulator(module: str):
    code = f"import sys, {module}; print(sorted(m for m in sys.modules if m.split('.')[0] == 'mrm_sim'))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    assert out.stdout.strip() == "[]", f"{module} pulled in {out.stdout.strip()}"


def test_model_packages_declare_mrm_description():
    for pkg in ("mrm_control", "mrm_hw_bridge", "mrm_sim", "mrm_tools"):
        xml = (SRC / pkg / "package.xml").read_text()
        assert "<exec_depend>mrm_description</exec_depend>" in xml, pkg
    assert "<exec_depend>mrm_sim</exec_depend>" not in (SRC / "mrm_control" / "package.xml").read_text()
