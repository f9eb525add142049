"""Refinement against the simulator on a closed-form response whose limit is known exactly.

The response is the larger of two smooth mechanisms (``refine_backend.max2``):
the paper's quadratic on a CCD misses its limit by several per cent, a
Gaussian process refined on the contour reaches the 1 % tolerance, the
simulator's own limits equal the closed form, and the numbers do not depend
on the worker count.
"""

from __future__ import annotations

import sys

import numpy as np
import pandas as pd
import pytest

from doe.cli import main
from doe.runner import run_campaign
from doe.study import load_study
from refine_backend import max2_limit
from refine_cases import study_text

REPO = __import__("pathlib").Path(__file__).resolve().parents[2]
REFINE = "\n[refine]\nbudget = 150\nbatch = 12\n"


@pytest.fixture
def gp_kind():
    """Refinement refines surrogate's "gp" kind (the default [refine] kind)."""
    import doe.study

    assert doe.study.DEFAULT_REFINE_KIND == "gp"


def _max2(tmp_path, name="s.toml", tail=REFINE):
    p = tmp_path / name
    p.write_text(study_text(shape="max2", friction_high=30.0, validation=10, tail=tail))
    return p


def test_quadratic_misses_the_kinked_limit_and_refinement_reaches_the_tolerance(tmp_path, gp_kind):
    study = _max2(tmp_path)
    s = run_campaign(study, out=tmp_path / "a", workers=2)  # tables: the report is test_refine_report's
    out = tmp_path / "a"
    checks = pd.read_csv(out / "limit_check.csv")
    exact = np.array([max2_limit(f, m) for f, m in zip(checks.friction, checks.mass)])
    # the simulator's first-crossing limit is the closed form's
    assert checks.true_limit.to_numpy() == pytest.approx(exact, abs=1e-6)
    # the paper's quadratic (limit_check.csv) misses it by far more than 1 %
    assert (checks.error.abs() / exact).max() > 0.1

    rounds = pd.read_csv(out / "refine.csv")
    assert rounds.stop.iloc[-1] == "tolerance" and rounds.stop.iloc[:-1].isna().all()
    assert rounds.max_rel_error.iloc[-1] <= 0.01 < rounds.max_rel_error.iloc[0]
    assert rounds.refine_runs.iloc[-1] <= 150
    # every simulation is counted: the new runs of each round, and the check runs once
    assert (rounds.simulations.diff().dropna() == (rounds.runs + rounds.check_runs).iloc[1:]).all()
    assert rounds.checked.iloc[-1] and rounds.check_runs.sum() > 0
    limits = pd.read_csv(out / "limits.csv")
    assert limits.confirmed.all() and len(limits) == 25
    assert limits.simulator_limit.to_numpy() == pytest.approx(exact, abs=1e-6)
    # the conservative limit is below the nominal one (side "upper")
    assert (limits.conservative_limit <= limits.nominal_limit + 1e-12).all()
    # the error is relative to the simulator's (here the closed form's) limit
    assert limits.rel_error.to_numpy() == pytest.approx(np.abs(limits.nominal_limit - exact) / exact,
                                                        rel=1e-9, abs=1e-15)
    # out of sample: the refined surrogate is trained on the design, validation and refinement
    # runs only, never on the check grid's simulator limits
    n_design = len(pd.read_csv(out / "results.csv"))
    n_validation = len(pd.read_csv(out / "validation.csv"))
    assert len(s.surrogate.model.y) == n_design + n_validation + rounds.refine_runs.iloc[-1]
    assert rounds.training_runs.iloc[-1] == len(s.surrogate.model.y)

    # off the grid, at points no run was placed on: a 6 x 6 grid between the levels
    rs = s.surrogate
    f, m = np.meshgrid(np.linspace(6.0, 29.0, 6), np.linspace(25.5, 34.5, 6))
    got = np.asarray(rs.limit("acceleration", target=120.0, friction=f, mass=m).value)
    want = np.vectorize(max2_limit)(f, m)
    assert np.max(np.abs(got - want) / want) < 0.02

    # the same study on one worker: the same tables, byte for byte
    run_campaign(study, out=tmp_path / "b", workers=1)
    for name in ("refine.csv", "limits.csv", "limit_check.csv", "results.csv"):
        assert (out / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name



def test_relative_error_is_against_the_simulator():
    from doe.refine import relative_errors

    # surrogate 1.1 against the simulator's 1.0: 10 %, not 1/11; none and none agree
    err = relative_errors(np.array([1.1, 0.9, np.nan, np.nan, 2.0]), np.array([1.0, 1.0, np.nan, 1.0, np.nan]))
    assert err[:2] == pytest.approx([0.1, 0.1], rel=1e-12)
    assert err[2] == 0.0 and np.isinf(err[3]) and np.isinf(err[4])

def test_budget_stops_a_surrogate_that_cannot_follow_the_kink(tmp_path):
    study = _max2(tmp_path, tail='\n[refine]\nkind = "quadratic"\nbudget = 12\nbatch = 6\n')
    run_campaign(study, out=tmp_path / "q", workers=2)
    rounds = pd.read_csv(tmp_path / "q" / "refine.csv")
    assert rounds.stop.iloc[-1] == "budget" and rounds.refine_runs.iloc[-1] == 12
    assert rounds.max_rel_error.iloc[-1] > 0.01
    assert len(rounds) == 3 and rounds.runs.tolist() == [0, 6, 6]


@pytest.mark.parametrize("tail, words", [
    ("tolerance = 0", ["[refine.tolerance]", "(0, 1)"]),
    ("tolerance = 2.0", ["[refine.tolerance]", "(0, 1)"]),
    ('budget = "many"', ["[refine.budget]", "expected an integer"]),
    ("batch = 0", ["[refine.batch]", ">= 1"]),
    ('kind = "kriging2"', ["[refine.kind]", "'kriging2'", "'quadratic'"]),
    ("grid = 1", ["[refine.grid]", "level count >= 2"]),
    ("grid = [5, 5, 5]", ["[refine.grid]", "friction, mass"]),
    ("grid = [[4.0, 30.0]]", ["[refine.grid[0]]", "friction = 4", "outside the design region"]),
    ("confidence = 1.5", ["[refine.confidence]", "(0.5, 1)"]),
    ("verify_jumps = -1", ["[refine.verify_jumps]", ">= 0"]),
    ("verify_jumps = 5000", ["[refine.verify_jumps]", "at most 1,000 jumps"]),
    ('verify_jumps = "all"', ["[refine.verify_jumps]", "expected an integer"]),
    ("tolerence = 0.01", ["[refine.tolerence]", "unknown key", "did you mean 'tolerance'"]),
])
def test_refine_table_mistakes_are_one_line_errors(tmp_path, capsys, tail, words):
    study = _max2(tmp_path, tail=f"\n[refine]\n{tail}\n")
    assert main(["design", str(study), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and str(study) in err
    for w in words:
        assert w in err, (w, err)
    assert not (tmp_path / "o").exists()


def test_refine_needs_a_fit(tmp_path, capsys):
    study = tmp_path / "s.toml"
    study.write_text(study_text(shape="max2", analysis_extra="fit = false", tail="\n[refine]\n"))
    assert main(["design", str(study)]) == 2
    assert "[refine]" in capsys.readouterr().err


def test_grid_defaults_and_explicit_points(tmp_path):
    s = load_study(_max2(tmp_path, tail="\n[refine]\n"))
    rf = s.refine
    assert (rf.tolerance, rf.batch, rf.grid_levels, len(rf.grid)) == (0.01, 8, (5, 5), 25)
    assert rf.grid[0] == {"friction": 5.0, "mass": 25.0} and rf.grid[-1] == {"friction": 30.0, "mass": 35.0}
    s = load_study(_max2(tmp_path, tail="\n[refine]\ngrid = [[10.0, 30.0], {friction = 20.0, mass = 26.0}]\n"))
    assert s.refine.grid == ({"friction": 10.0, "mass": 30.0}, {"friction": 20.0, "mass": 26.0})
    assert s.refine.grid_levels is None
    # a study without [refine] says so in its canonical form, and hashes unlike one with it
    plain = load_study(_max2(tmp_path, tail=""))
    assert plain.refine is None and plain.to_dict()["refine"] is None and plain.hash() != s.hash()


def test_components_reach_the_tolerance_off_the_grid_too(tmp_path):
    """The model declares peak_effort the larger of its two mechanisms: recording them makes
    refinement fit each smooth mechanism ([refine] kind defaults to "maximum")."""
    text = study_text(shape="max2", friction_high=30.0, validation=10, tail=REFINE)
    text = text.replace('[[responses]]\nname = "peak_effort"\n',
                        '[[responses]]\nname = "peak_effort"\n\n[[responses]]\nname = "effort_accel"\n'
                        '\n[[responses]]\nname = "effort_brake"\n')
    p = tmp_path / "m.toml"
    p.write_text(text)
    assert load_study(p).refine.kind == "maximum"
    assert load_study(p).refine.components == ("effort_accel", "effort_brake")
    s = run_campaign(p, out=tmp_path / "m", workers=2)
    rounds = pd.read_csv(tmp_path / "m" / "refine.csv")
    assert rounds.stop.iloc[-1] == "tolerance"
    limits = pd.read_csv(tmp_path / "m" / "limits.csv")
    exact = np.array([max2_limit(f, m) for f, m in zip(limits.friction, limits.mass)])
    assert limits.simulator_limit.to_numpy() == pytest.approx(exact, abs=1e-6)
    assert limits.confirmed.all() and (limits.rel_error <= 0.01).all()
    # off the grid too, and tighter than the direct GP's 2 % (test above); the direct GP's
    # cost for the same tolerance is measured by benchmarks/bench_limit_accuracy.py
    f, m = np.meshgrid(np.linspace(6.0, 29.0, 6), np.linspace(25.5, 34.5, 6))
    got = np.asarray(s.surrogate.limit("acceleration", target=120.0, friction=f, mass=m).value)
    want = np.vectorize(max2_limit)(f, m)
    assert np.max(np.abs(got - want) / want) < 0.01
    assert s.surrogate.kind == "maximum" and s.surrogate.component_names == ["effort_accel", "effort_brake"]
    _hyperparameters_follow_the_documented_schedule(rounds)


def _hyperparameters_follow_the_documented_schedule(rounds):
    """docs/outputs.md: optimised at round 0, re-optimised when the runs grew 1.5 times since the
    last optimisation and the simulator has not checked yet, kept otherwise (never after the check)."""
    last, checked = rounds.training_runs.iloc[0], False
    assert rounds.hyperparameters.iloc[0] == "optimised"
    for _, row in rounds.iloc[1:].iterrows():
        want = "re-optimised" if not checked and row.training_runs >= 1.5 * last else "kept"
        assert row.hyperparameters == want, (row["round"], row.hyperparameters, want)
        if want == "re-optimised":
            last = row.training_runs
        checked = checked or bool(row.checked)


@pytest.mark.parametrize("tail, words", [
    ('kind = "maximum"\ncomponents = ["effort_accel", "effort_brake"]', ["[refine.components]", "'effort_accel'",
                                                                         "not a recorded response"]),
    ('kind = "gp"\ncomponents = ["effort_accel", "effort_brake"]', ["[refine.components]", "only kind"]),
    ('kind = "maximum"\ncomponents = ["peak_effort"]', ["[refine.components]", "at least two"]),
])
def test_component_mistakes_are_one_line_errors(tmp_path, capsys, tail, words):
    study = _max2(tmp_path, tail="\n[refine]\n" + tail + "\n")
    assert main(["design", str(study)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and all(w in err for w in words), err


def test_a_gp_refinement_too_large_for_memory_is_refused_at_load(tmp_path, capsys):
    """Memory bounds a GP refinement, not time: 2,500 LHS runs + the budget now load (the old
    2,000-run refusal is gone), 3,850 + the budget would hold more n x n matrices than the
    refinement may take and are refused in one line before anything runs."""
    from doe.study.refine_table import GP_MEMORY, gp_matrices, max_gp_training

    text = study_text(shape="max2", friction_high=30.0, validation=10, tail=REFINE)
    study = tmp_path / "big.toml"
    study.write_text(text.replace('type = "ccd"\nface = "faced"', 'type = "lhs"\nruns = 2500'))
    rf = load_study(study).refine
    gps = len(rf.components) if rf.kind == "maximum" else 1
    bound = max_gp_training(gps)
    # the bound is the largest n whose 2 gps + 4 matrices of n x n float64 fit in the memory allowed
    assert 8 * gp_matrices(gps) * bound ** 2 <= GP_MEMORY < 8 * gp_matrices(gps) * (bound + 1) ** 2
    assert 2_660 <= bound
    study.write_text(text.replace('type = "ccd"\nface = "faced"', 'type = "lhs"\nruns = 3850'))
    assert main(["run", str(study), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert "[refine.kind]" in err and "4,010" in err and f"more than {bound:,}" in err and "GiB" in err, err
    assert not (tmp_path / "out").exists()
    # the paper's quadratic refines any size
    study.write_text(study.read_text().replace("[refine]\n", '[refine]\nkind = "quadratic"\n'))
    assert load_study(study).refine.kind == "quadratic"


def test_a_refinement_over_many_runs_records_where_its_hyperparameters_came_from(tmp_path, gp_kind):
    """Past surrogate.gp.HYPERPARAMETER_RUNS training runs the refined GP's hyperparameters are
    optimised on that many space-filling runs, and the GP is conditioned on all of them: the
    surrogate file says so, in every round's refit (kept hyperparameters) too."""
    import json

    from surrogate.gp import HYPERPARAMETER_RUNS

    text = study_text(shape="max2", friction_high=30.0, validation=10,
                      tail="\n[refine]\nbudget = 24\nbatch = 12\nverify = 4\n")
    study = tmp_path / "many.toml"
    study.write_text(text.replace('type = "ccd"\nface = "faced"', 'type = "lhs"\nruns = 300'))
    run_campaign(study, out=tmp_path / "out", workers=2)
    doc = json.loads((tmp_path / "out" / "surrogate.json").read_text())
    rounds = pd.read_csv(tmp_path / "out" / "refine.csv")
    st = doc["statistics"]
    assert st["n"] == rounds.training_runs.iloc[-1] > HYPERPARAMETER_RUNS
    assert st["hyperparameter_runs"] == HYPERPARAMETER_RUNS
    assert len(doc["model"]["y_train"]) == st["n"]  # conditioned on every run
    assert any(f"{HYPERPARAMETER_RUNS} space-filling runs" in n for n in st["optimizer_notes"])


def test_the_documented_gp_run_bounds_are_the_codes():
    """docs/study_files.md quotes max_gp_training for one, two and three GPs: the same numbers."""
    import re
    from pathlib import Path

    from doe.study.refine_table import max_gp_training

    text = " ".join((Path(__file__).resolve().parents[2] / "docs" / "study_files.md").read_text().split())
    m = re.search(r"([\d,]+) runs for `kind = \"gp\"`, ([\d,]+) for the maximum of two GPs, ([\d,]+) for three",
                  text)
    assert m, "the bounds' sentence is gone from docs/study_files.md"
    assert [int(g.replace(",", "")) for g in m.groups()] == [max_gp_training(n) for n in (1, 2, 3)]


@pytest.mark.parametrize("kind", ["gp", "quadratic"])
def test_one_surrogate_of_a_declared_maximum_is_warned_of_the_ridge(tmp_path, kind):
    import warnings

    from doe.study import StudyWarning

    text = (REPO / "studies" / "cable_lift_ccd.toml").read_text()
    study = tmp_path / f"{kind}.toml"
    study.write_text(text.replace("[refine]\n", f'[refine]\nkind = "{kind}"\n', 1))
    with pytest.warns(StudyWarning, match="cannot follow the ridge") as caught:
        assert load_study(study).refine.kind == kind
    (w,) = [c for c in caught if issubclass(c.category, StudyWarning)]
    assert str(study) in str(w.message) and f'[refine] kind = "{kind}"' in str(w.message)
    assert "peak_effort_after_stop" in str(w.message)  # the components it fits as one
    with warnings.catch_warnings():
        warnings.simplefilter("error", StudyWarning)  # the shipped study (the maximum by default): none
        assert load_study(REPO / "studies" / "cable_lift_ccd.toml").refine.kind == "maximum"
