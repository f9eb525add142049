"""The shipped studies, run to completion, still give their pinned headline results.

The record is ``tests/pinned/shipped_results.json``, written by
``python tools/pin_results.py`` (which also defines what is pinned and each
value's tolerance). A failure names every value that moved, its pinned and new
value, by how much, the response and runs it is made of, then per layer of the pipeline
(design, simulation, the simulator's limit, statistics, inversion, refinement) what moved
and the tests that should have caught it first, and the command that re-pins it when the
change is meant.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("pin_results", REPO / "tools" / "pin_results.py")
pin = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(pin)

RECORD = pin.load_record()
STUDIES = pin.shipped_studies()


def test_every_shipped_study_is_pinned_and_nothing_else():
    assert set(RECORD["studies"]) == {p.stem for p in STUDIES}, (
        f"shipped studies and {pin.RECORD.relative_to(REPO)} disagree: run `{pin.COMMAND}`")


def test_the_record_states_its_tolerances():
    for study in RECORD["studies"].values():
        for key, v in study["values"].items():
            assert v["kind"] in RECORD["tolerances"], key
            if isinstance(v["value"], float):
                assert v["rtol"] == pin.TOLERANCES[v["kind"]][0] and v["atol"] == pin.TOLERANCES[v["kind"]][1], key


@pytest.mark.parametrize("path", STUDIES, ids=[p.stem for p in STUDIES])
def test_shipped_study_reproduces_its_pinned_headlines(path, tmp_path):
    pinned = RECORD["studies"].get(path.stem)
    if pinned is None:
        pytest.fail(f"{path.stem} is not pinned: run `{pin.COMMAND} {path.stem}`")
    values = pin.run_and_extract(path, tmp_path)
    changed = pinned["study_sha256"] != pin.study_sha256(path)
    problems = pin.compare(path.stem, pinned["values"], values, changed, model=pin.study_model(path))
    assert not problems, "\n".join(problems)


def test_compare_names_the_value_that_moved_and_by_how_much():
    pinned = {"limit_check[friction=30, mass=30].true_limit": {"value": 1.25, "unit": "m/s^2", "kind": "limit",
                                                               "rtol": 1e-6, "atol": 1e-9},
              "best_friction": {"value": 20.0, "unit": "N*m", "kind": "level", "rtol": 0.0, "atol": 0.0},
              "fit.r2": {"value": 0.97, "unit": "-", "kind": "statistic", "rtol": 0.0, "atol": 1e-6}}
    now = {"limit_check[friction=30, mass=30].true_limit": {"value": 1.26, "unit": "m/s^2", "kind": "limit"},
           "best_friction": {"value": 20.0, "unit": "N*m", "kind": "level"},
           "fit.r2": {"value": 0.9700004, "unit": "-", "kind": "statistic"},
           "fit.adj_r2": {"value": 0.95, "unit": "-", "kind": "statistic"}}
    lines = pin.compare("cable_lift_ccd", pinned, now, study_changed=True)
    text = "\n".join(lines)
    assert lines[0].startswith("cable_lift_ccd: 2 headline value(s) differ") and "study file changed" in text
    assert ("limit_check[friction=30, mass=30].true_limit: pinned 1.25 m/s^2, now 1.26 (moved +0.01, +0.8 %"
            in text)
    assert "fit.adj_r2: new value 0.95 -, not pinned" in text
    assert "fit.r2" not in text and "best_friction" not in text  # within tolerance, exact
    assert lines[-1] == ("If the change is deliberate, re-pin with `python tools/pin_results.py cable_lift_ccd` "
                         "and let the diff be reviewed.")


def test_a_failure_names_the_response_the_runs_and_the_tests_that_should_have_caught_it():
    sim = {"value": 80.0, "unit": "N", "kind": "simulated", "rtol": 1e-6, "atol": 1e-9}
    pinned = {"design_runs_done": {"value": 35, "unit": "-", "kind": "level"},
              "results.mean(peak_effort_braking)": sim,
              "run[friction=10].peak_effort": {**sim, "value": 100.0},
              "fit.r2": {"value": 0.97, "unit": "-", "kind": "statistic", "rtol": 0.0, "atol": 1e-6},
              "nominal_limit[friction=30, mass=30].value": {"value": 1.2, "unit": "m/s^2", "kind": "limit",
                                                            "rtol": 1e-6, "atol": 1e-9}}
    now = {"design_runs_done": {"value": 35, "unit": "-", "kind": "level"},
           "results.mean(peak_effort_braking)": {"value": 82.4, "unit": "N", "kind": "simulated"},
           "run[friction=10].peak_effort": {"value": 99.0, "unit": "N", "kind": "simulated"},
           "fit.r2": {"value": 0.96, "unit": "-", "kind": "statistic"},
           "nominal_limit[friction=30, mass=30].value": {"value": 1.2, "unit": "m/s^2", "kind": "limit"}}
    lines = pin.compare("cable_lift_ccd", pinned, now, study_changed=False, model="cable_lift_hobm")
    text = "\n".join(lines)
    assert "[response peak_effort_braking: the mean over the 35 design runs]" in text
    assert "moved +2.4, +3 %" in text
    assert "[response peak_effort of the run at friction=10]" in text
    # the simulation moved first: its physics tests are named, the statistics follow it
    sim_line = next(ln for ln in lines if ln.strip().startswith("the simulation changed"))
    assert "2 value(s), largest +3 % (results.mean(peak_effort_braking))" in sim_line
    assert "tests/sim/test_physics_properties.py" in sim_line and "downstream" not in sim_line
    stat_line = next(ln for ln in lines if ln.strip().startswith("the quadratic's fit statistics changed"))
    assert "downstream of simulation" in stat_line and "tests/surrogate/test_coefficient_intervals.py" in stat_line
    assert lines.index(sim_line) < lines.index(stat_line)
    assert "surrogate's limit changed" not in text  # the limit held


@pytest.mark.parametrize("key, layer", [("results.max(peak_effort)", "simulation"),
                                        ("torques.peak_tau2_hobm", "simulation"),
                                        ("best_friction", "simulation"),
                                        ("limit_check[friction=15, mass=30].true_limit", "simulator limit"),
                                        ("limit_check[friction=15, mass=30].surrogate_limit", "inversion"),
                                        ("nominal_limit[friction=30, mass=30].value", "inversion"),
                                        ("refined_limit[friction=30, mass=30].value", "refinement"),
                                        ("refine.max_rel_error", "refinement"),
                                        ("validation.rmse", "statistics"), ("design_runs_done", "design")])
def test_every_pinned_kind_of_value_has_a_layer_and_tests_that_exist(key, layer):
    assert pin.layer_of(key) == layer
    tests = pin.LAYERS[layer][1] or pin.PHYSICS_TESTS["cable_lift_hobm"]
    assert all((REPO / t).exists() for t in tests)


def test_every_shipped_model_has_physics_tests_that_exist():
    for path in STUDIES:
        tests = pin.PHYSICS_TESTS[pin.study_model(path)]
        assert tests and all((REPO / t).exists() for t in tests), path.stem
