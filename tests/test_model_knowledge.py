"""Models own their knowledge: doe/ names no model's factor or response, and any two factors get a report.

The names come from the registered models (their parameters, i.e. the
factors a study can vary, and their responses) and from the factor names of
the shipped studies; ``doe/`` must hold none of them as a string literal, nor
the paper's 120 N target as a number. The defaults live on the models
(``sim_backend.model.AnalysisDefaults``), the report sections too
(``ReportSection``).
"""

from __future__ import annotations

import ast
import re
import tomllib
from pathlib import Path

import pandas as pd
import pytest

from sim_backend import registry
from sim_backend.model import CAPABILITIES, Model

ROOT = Path(__file__).resolve().parents[1]


def model_names() -> set[str]:
    names: set[str] = set()
    for n in registry.names():
        b = registry.get_backend(n)
        names |= set(b.parameters) | set(b.responses)
    for p in (ROOT / "studies").glob("*.toml"):
        names |= {f["name"] for f in tomllib.loads(p.read_text()).get("factors", [])}
    return names


def test_doe_names_no_factor_or_response_of_a_model():
    names = model_names()
    assert {"acceleration", "friction", "payload_mass", "peak_effort", "peak_effort_after_stop",
            "peak_tau_max_hobm", "mass", "motion_time"} <= names  # the scan knows what to look for
    hits = []
    for p in sorted((ROOT / "doe").rglob("*.py")):
        for node in ast.walk(ast.parse(p.read_text(), filename=str(p))):
            if not isinstance(node, ast.Constant):
                continue
            v = node.value
            if (isinstance(v, str) and v in names) or (isinstance(v, float) and v == 120.0):
                hits.append(f"{p.relative_to(ROOT)}:{node.lineno}: {v!r}")
    assert not hits, "model knowledge in doe/: " + "; ".join(hits)


@pytest.mark.parametrize("name", registry.names())
def test_models_declare_consistent_defaults_and_sections(name):
    b = registry.get_backend(name)
    assert isinstance(b, Model)
    assert b.capabilities <= set(CAPABILITIES)
    d = b.analysis_defaults
    for parameter in (d.solve, d.tune):
        assert parameter is None or parameter in b.parameters
    assert d.response in b.responses and d.side in ("upper", "lower")
    for s in b.report_sections:
        assert set(s.responses) <= set(b.responses) and set(s.roles.values()) <= set(b.responses)


def test_missing_capability_is_one_line(tmp_path):
    from sim_backend.errors import CapabilityError

    class Bare(Model):
        name = "bare"

    with pytest.raises(CapabilityError, match=r"^model 'bare' cannot simulate one point .*declares: nothing"):
        Bare().simulate({})
    with pytest.raises(CapabilityError, match="cannot export a point's MuJoCo model"):
        Bare().export_mjcf({}, tmp_path / "x.xml")
    assert not (tmp_path / "x.xml").exists()


TWO_FACTORS = """
[study]
name = "mass_acceleration"
model = "cable_lift_hobm"
seed = 3

[[factors]]
name = "mass"
units = "kg"
low = 20.0
high = 40.0
parameter = "payload_mass"

[[factors]]
name = "acceleration"
units = "m/s^2"
low = 1.2
high = 2.4

[design]
type = "ccd"
face = "faced"

[trajectory]
dwell = 1.0

[[responses]]
name = "peak_effort"

[analysis]
validation_runs = 6
"""


def test_two_factor_study_without_the_tuned_factor_gets_a_limit_report(tmp_path):
    """mass x acceleration: the model's solve factor gives the limit section; no 'Best mass'."""
    from doe.pipeline import run_study
    from doe.study import load_study

    path = tmp_path / "two.toml"
    path.write_text(TWO_FACTORS)
    study = load_study(path)
    # the model's defaults, resolved to this study's factors
    assert (study.analysis.target, study.analysis.solve, study.analysis.side) == (120.0, "acceleration", "upper")
    assert study.analysis.tune is None  # friction is not a factor here
    out = tmp_path / "out"
    run_study(path, out=out, workers=1)
    page = (out / "report.html").read_text()
    assert 'id="limit-curves"' in page and "Acceleration limit for 120" in page
    assert "Best mass" not in page and 'id="window"' not in page
    assert (out / "figures" / "limit_vs_mass.png").is_file()
    # the summary's limit is the surrogate's, which the simulator's own root search confirms
    shown = float(re.search(r'id="summary-limit">([^<]+)<', page).group(1))
    lc = pd.read_csv(out / "limit_check.csv")
    centre = lc[lc["mass"] == 30.0].iloc[0]
    assert centre["true_status"] == "inside"
    assert shown == pytest.approx(centre["surrogate_limit"], rel=5e-3)
    assert shown == pytest.approx(centre["true_limit"], rel=0.05)
