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


#: study name -> its headline values, run once into the module's folder (the pinned values and
#: the first screen read the same run: a shipped study takes from seconds to minutes)
_RUNS: dict[str, dict] = {}


@pytest.fixture(scope="module")
def shipped_run(tmp_path_factory):
    """``shipped_run(path) -> (folder, headline values)``: the study run to completion, once per module."""
    base = tmp_path_factory.mktemp("shipped")

    def run(path: Path):
        if path.stem not in _RUNS:
            _RUNS[path.stem] = pin.run_and_extract(path, base)
        return base / path.stem, _RUNS[path.stem]

    return run


@pytest.mark.parametrize("path", STUDIES, ids=[p.stem for p in STUDIES])
def test_shipped_study_reproduces_its_pinned_headlines(path, shipped_run):
    pinned = RECORD["studies"].get(path.stem)
    if pinned is None:
        pytest.fail(f"{path.stem} is not pinned: run `{pin.COMMAND} {path.stem}`")
    _, values = shipped_run(path)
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


#: what the first screen of a study with a limit question shows (issue 25: at 1366 x 768)
ANSWER_IDS = ["answer-limit", "answer-safe", "answer-verification", "answer-table"]
SCREEN = (1366, 768)


def _asks_a_limit(path: Path) -> bool:
    import tomllib

    an = tomllib.loads(path.read_text()).get("analysis", {})
    return an.get("fit", True) is not False and an.get("target") is not None and bool(an.get("solve"))


@pytest.mark.parametrize("path", STUDIES, ids=[p.stem for p in STUDIES])
def test_shipped_report_answers_on_its_first_screen(path, shipped_run, tmp_path):
    """At 1366 x 768 in Chromium a shipped study's report shows, without scrolling, its limit, the
    safe value, the verification statement and the answer table; a study that asks no limit says
    so there, in its conditions' words."""
    import re
    import sys

    sys.path.insert(0, str(REPO / "tests" / "report"))
    from chromium import executable, first_screen

    if executable() is None:
        pytest.skip("chromium is not installed")
    out, _ = shipped_run(path)
    report = out / "report.html"
    page = report.read_text(encoding="utf-8")
    asks = _asks_a_limit(path)
    ids = ANSWER_IDS if asks else ["answer-no-question"]
    placed = first_screen(report, [*ids, "conditions-sentence"], tmp_path, *SCREEN)
    assert placed["width"] == SCREEN[0]
    for i in ids:
        at = placed["ids"][i]
        assert at is not None, f"{path.stem}: no #{i} on the page"
        assert at["visible"] and at["bottom"] <= SCREEN[1] and at["right"] <= SCREEN[0], (path.stem, i, at)
    sentence = placed["ids"]["conditions-sentence"]
    if sentence and sentence["text"].strip():
        assert sentence["visible"] and sentence["bottom"] <= SCREEN[1], (path.stem, sentence)
    if asks:
        assert re.fullmatch(r"[0-9.]+(e[-+]?[0-9]+)?", placed["ids"]["answer-limit"]["text"]), path.stem
        assert placed["ids"]["answer-verification"]["text"].startswith(("Verified", "Unverified"))
    else:
        said = placed["ids"]["answer-no-question"]["text"]
        conditions = re.search(r'<table id="conditions-table">(.*?)</table>', page, re.S).group(1)
        assert said.startswith("No limit question") and said[1:].rstrip(".") in re.sub(r"<[^>]+>", "", conditions)
        assert 'id="answer-limit"' not in page and 'id="answer-table"' not in page
