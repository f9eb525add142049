"""The packages import one way: doe uses sim_backend and surrogate, never the reverse.

Inside each package the modules import one way too: no import circle (every
import statement counts, also those inside functions or under TYPE_CHECKING),
and the campaign engine never imports the report. Checked on the source with
``ast``, and by importing ``surrogate`` in a fresh interpreter.
"""

from __future__ import annotations

import ast
import graphlib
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


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def module_imports(package: str) -> dict[str, set[str]]:
    """Module of ``package`` -> the modules of ``package`` it imports (``from a import b``: ``a.b`` when a module)."""
    modules = {_module_name(p): p for p in sorted((ROOT / package).rglob("*.py"))}
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        deps = set()
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            if isinstance(node, ast.Import):
                deps.update(a.name for a in node.names if a.name in modules)
            elif isinstance(node, ast.ImportFrom) and node.module:
                base = node.module if node.level == 0 else ".".join(
                    name.split(".")[:len(name.split(".")) - node.level + (path.name == "__init__.py")]
                    + [node.module])
                subs = {f"{base}.{a.name}" for a in node.names if f"{base}.{a.name}" in modules}
                deps.update(subs or ({base} if base in modules else set()))
        graph[name] = deps - {name}
    return graph


@pytest.mark.parametrize("package", ["doe", "surrogate", "sim_backend"])
def test_no_import_circle_inside_a_package(package):
    graph = module_imports(package)
    assert len(graph) > 5  # the walk saw the package's modules
    try:
        tuple(graphlib.TopologicalSorter(graph).static_order())
    except graphlib.CycleError as exc:
        pytest.fail(f"import circle in {package}: {' -> '.join(exc.args[1])}")


def test_the_circle_check_sees_a_circle(tmp_path, monkeypatch):
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("def f():\n    from pkg.b import g\n")
    (pkg / "b.py").write_text("from pkg import a\n")
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    graph = module_imports("pkg")
    assert graph["pkg.a"] == {"pkg.b"} and graph["pkg.b"] == {"pkg.a"}
    with pytest.raises(graphlib.CycleError):
        tuple(graphlib.TopologicalSorter(graph).static_order())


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
    """Only doe.pipeline (``doe run``) and the commands compose the campaign with the report."""
    engine = [ROOT / "doe" / "runner.py", ROOT / "doe" / "limits.py", ROOT / "doe" / "refine.py",
              ROOT / "doe" / "refine_verify.py",
              *sorted((ROOT / "doe" / "campaign").glob("*.py")), *sorted((ROOT / "doe" / "folder").glob("*.py"))]
    for p in engine:
        mods = imported_modules(p)
        assert not [m for m in mods if m.startswith("doe.report")], (p.name, sorted(mods))


@pytest.mark.parametrize("package", ["campaign", "folder"])
def test_importing_a_doe_subpackage_imports_none_of_its_modules(package):
    """The CLI's start-up stays light: ``doe.campaign`` and ``doe.folder`` only document their modules."""
    assert not imported_modules(ROOT / "doe" / package / "__init__.py")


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
