"""The shipped studies, run to completion, still give their pinned headline results.

The record is ``tests/pinned/shipped_results.json``, written by
``python tools/pin_results.py`` (which also defines what is pinned and each
value's tolerance). A failure names every value that moved, its pinned and new
value, by how much, and the command that re-pins it when the change is meant.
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
    problems = pin.compare(path.stem, pinned["values"], values, changed)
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
