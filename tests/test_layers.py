"""The packages import one way: doe uses sim_backend and surrogate, never the reverse.

Checked on the source with ``ast`` (every import statement, also those inside
functions), and by importing ``surrogate`` in a fresh interpreter.
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def imported_modules(path: Path) -> set[str]:
    """Every module an import statement of ``path`` names (absolute imports only)."""
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out.add(node.module)
    return out


def _top(name: str) -> str:
    return name.split(".")[0]


@pytest.mark.parametrize("package", ["sim_backend", "surrogate"])
def test_lower_packages_never_import_doe(package):
    offenders = {str(p.relative_to(ROOT)): sorted(m for m in imported_modules(p) if _top(m) == "doe")
                 for p in sorted((ROOT / package).rglob("*.py"))}
    offenders = {k: v for k, v in offenders.items() if v}
    assert not offenders, f"{package} imports doe: {offenders}"
    # and the packages exist (the walk saw files)
    assert any((ROOT / package).rglob("*.py"))


def test_surrogate_and_sim_backend_do_not_import_each_other():
    for package, other in (("surrogate", "sim_backend"), ("sim_backend", "surrogate")):
        bad = [str(p.relative_to(ROOT)) for p in (ROOT / package).rglob("*.py")
               if any(_top(m) == other for m in imported_modules(p))]
        assert not bad, f"{package} imports {other}: {bad}"


def test_campaign_engine_does_not_import_the_report():
    mods = imported_modules(ROOT / "doe" / "runner.py")
    assert not [m for m in mods if m.startswith("doe.report")], sorted(mods)


def test_report_does_not_rebuild_the_model():
    """The report draws what the run wrote; it never builds trajectories or simulates."""
    for p in (ROOT / "doe" / "report").rglob("*.py"):
        mods = imported_modules(p)
        bad = [m for m in mods if m.startswith(("sim_backend.trajectory", "sim_backend.workspace",
                                                "sim_backend.cable_lift", "sim_backend.coupled", "mujoco"))]
        assert not bad, f"{p.relative_to(ROOT)} imports {bad}"


def test_import_surrogate_pulls_in_no_simulator_plot_or_doe():
    code = ("import sys, json; import surrogate; "
            "print(json.dumps(sorted({m.split('.')[0] for m in sys.modules})))")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT,
                         env={"PYTHONPATH": str(ROOT), "PATH": ""}, check=True)
    loaded = set(json.loads(res.stdout))
    assert "surrogate" in loaded
    assert not loaded & {"mujoco", "matplotlib", "doe", "sim_backend"}, sorted(loaded & {
        "mujoco", "matplotlib", "doe", "sim_backend"})
