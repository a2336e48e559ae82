"""The robot model lives in mrm_description: control and the real CAN bridge never import the simulator."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / "src"
# Modules outside mrm_sim that run the simulated plant on purpose (emulated modules, mrm sim / bench).
SIM_USERS = {"mrm_tools", "mrm_bringup", "mrm_hw_bridge/mrm_hw_bridge/emulator/bus.py",
             "mrm_hw_bridge/mrm_hw_bridge/nodes/module_emulator.py"}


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
