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


def test_answering_a_limit_from_a_file_imports_no_fitting_library(tmp_path):
    """``doe limit`` on a saved surrogate: loading it, inverting it and its interval need numpy
    and scipy's special functions, never statsmodels or scipy.stats (about 1 s of imports). The
    answers are those of the fitted object in this process, bit for bit."""
    import numpy as np
    import pandas as pd

    import surrogate

    rng = np.random.default_rng(3)
    x = rng.uniform(-1, 1, size=(20, 2))
    d = pd.DataFrame({"a": x[:, 0], "b": x[:, 1], "y": 1 + x[:, 0] + 2 * x[:, 1] + 0.5 * x[:, 1] ** 2
                      + rng.normal(0, 0.1, 20)})
    rs = surrogate.fit(d, ["a", "b"], "y")
    rs.save(tmp_path / "s.json")
    code = ("import sys, json, surrogate; rs = surrogate.load(sys.argv[1]); "
            "r = rs.limit('b', target=2.0, at={'a': 0.1}, confidence=0.95); lo, hi = rs.predict_interval(a=0.2, b=0.3); "
            "print(json.dumps({'mods': sorted(m for m in sys.modules if m.startswith(('statsmodels', 'scipy.stats'))), "
            "'limit': float(r.value), 'interval': [float(lo), float(hi)]}))")
    res = subprocess.run([sys.executable, "-c", code, str(tmp_path / "s.json")], capture_output=True, text=True,
                         cwd=ROOT, env={"PYTHONPATH": str(ROOT), "PATH": ""}, check=True)
    out = json.loads(res.stdout)
    assert out["mods"] == []
    lo, hi = rs.predict_interval(a=0.2, b=0.3)
    assert 0.0 < out["limit"] == float(rs.limit("b", target=2.0, at={"a": 0.1}, confidence=0.95).value) < 1.0
    assert out["interval"] == [float(lo), float(hi)]
    # the half-width is the textbook t(0.975, df) times the standard error (scipy.stats' quantile)
    from scipy import stats

    half = stats.t.ppf(0.975, rs.stats["df_resid"]) * float(rs.predict_std(a=0.2, b=0.3))
    assert (out["interval"][1] - out["interval"][0]) / 2 == pytest.approx(half, rel=1e-12)
