"""surrogate is a lower layer: it imports no doe, no simulator, no plotting, and has no import circle."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[2] / "surrogate"


def _imports(path: Path) -> set[str]:
    """Modules imported anywhere in ``path`` (module level and inside functions)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
            out.update(f"{node.module}.{a.name}" for a in node.names)
    return out


def test_no_module_imports_doe_or_the_simulator():
    for path in PKG.glob("*.py"):
        bad = [m for m in _imports(path) if m.split(".")[0] in ("doe", "sim_backend", "mujoco", "matplotlib")]
        assert not bad, f"{path.name} imports {bad}"


def test_no_import_circle_inside_surrogate():
    modules = {f"surrogate.{p.stem}" if p.stem != "__init__" else "surrogate": p for p in PKG.glob("*.py")}
    graph = {m: {i for i in _imports(p) if i in modules and i != "surrogate"} for m, p in modules.items()}
    state: dict[str, int] = {}

    def visit(m, stack):
        state[m] = 1
        for n in graph[m]:
            if state.get(n) == 1:
                pytest.fail("import circle: " + " -> ".join(stack + [m, n]))
            if n not in state:
                visit(n, stack + [m])
        state[m] = 2

    for m in graph:
        if m not in state:
            visit(m, [])


def test_import_surrogate_stays_light():
    code = ("import sys, surrogate; print(','.join(m for m in ('mujoco', 'matplotlib', 'doe', 'sklearn', "
            "'sim_backend') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=PKG.parent, env={"PYTHONPATH": str(PKG.parent), "PATH": ""})
    assert out.stdout.strip() == ""
