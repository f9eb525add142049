"""Inputs a user gets wrong: one line, exit 2, nothing written, never a traceback."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

REPORT_TESTS = Path(__file__).resolve().parents[1] / "report"
if str(REPORT_TESTS) not in sys.path:
    sys.path.insert(0, str(REPORT_TESTS))

import report_folders as rf  # noqa: E402

COUPLED = (Path(__file__).resolve().parents[2] / "studies" / "coupled_torques.toml").read_text()


def test_output_with_a_nul_is_refused(study_file, refused, tmp_path):
    study = study_file(('seed = 20261212', 'seed = 20261212\noutput = "a\\u0000b"'))
    refused(["design", study], "[study.output]", "control characters")


def test_a_path_of_no_finite_length_is_refused(study_file, refused, tmp_path):
    study = study_file(("start = [1.3, 1.2, 1.0]", "start = [1e308, 1.2, 1.0]"))
    refused(["design", study, "--out", tmp_path / "out"], "[trajectory]", "not a finite length")


def test_a_far_path_is_judged_by_its_end_points(study_file, refused, tmp_path):
    study = study_file(("start = [1.3, 1.2, 1.0]", "start = [1e6, 1.2, 1.0]"))
    refused(["design", study, "--out", tmp_path / "out"], "[trajectory]", "t = 0")


def test_coupled_sample_dt_too_fine_is_refused(study_file, refused, tmp_path):
    study = study_file(("[trajectory]", "[trajectory]\nsample_dt = 1e-300"), base=COUPLED)
    refused(["run", study, "--out", tmp_path / "out", "--quiet"], "[trajectory.sample_dt]", "GiB")


def test_a_malformed_scheduler_address_is_one_line(refused, tmp_path):
    pytest.importorskip("distributed")
    refused(["run", "studies/cable_lift_ccd.toml", "--out", tmp_path / "out", "--quiet", "--executor", "dask",
             "--scheduler", "not an address"], "'not an address'", "tcp://host:8786")


@pytest.mark.parametrize("scale, value", [(None, np.inf), (1e200, None), (None, -np.inf)])
def test_doe_fit_refuses_values_whose_squares_overflow(refused, tmp_path, scale, value):
    rng = np.random.default_rng(1)
    x = rng.uniform(0, 1, (15, 2))
    df = pd.DataFrame({"a": x[:, 0], "b": x[:, 1], "y": 1 + x[:, 0] + x[:, 1] ** 2})
    if scale is not None:
        df["y"] *= scale
    if value is not None:
        df.loc[3, "y"] = value
    table = tmp_path / "t.csv"
    df.to_csv(table, index=False)
    refused(["fit", table, "--factors", "a,b", "--response", "y", "--out", tmp_path / "out"],
            "column 'y'", "finite and within ±1e+150")


@pytest.fixture
def folder(tmp_path):
    return rf.make_oscillation_folder(tmp_path / "osc")[0]


@pytest.mark.parametrize("file, text, needle", [
    ("study.json", "[]", "the file must be an object"),
    ("study.json", '{"study": {"name": "x", "factors": "abc"}}', "study.factors must be an array"),
    ("study.json", '{"study": {"name": "x", "factors": ["a"]}}', "study.factors[0] must be an object"),
    ("study.json", '{"study": {"analysis": [1]}}', "study.analysis must be an object"),
    ("study.json", '{"study": {"analysis": {"target": "abc"}}}', "study.analysis.target must be a number"),
    ("study.json", '{"study": {"analysis": {"target": true}}}', "study.analysis.target must be a number"),
    ("study.json", '{"study": {"model": "cable_lift_hobm"}, "model": {"report_sections": [5]}}',
     "model.report_sections[0] must be an object"),
    ("study.json", "[" * 100000 + "]" * 100000, "nested too deeply"),
    ("timings.json", "[]", "the file must be an object"),
    ("timings.json", '{"phases": [1]}', "phases must be an object"),
    ("timings.json", '{"phases": {"simulate": "x"}}', "phases.simulate must be a number"),
    ("timings.json", '{"notes": 5}', "notes must be an array"),
])
def test_doe_report_on_a_hand_edited_file_is_one_line(folder, refused, file, text, needle):
    (folder / file).write_text(text)
    refused(["report", folder], f"{folder / file}", needle)
    assert not (folder / "report.html").exists()


def test_doe_report_on_text_in_a_factor_column_is_one_line(folder, refused):
    res = pd.read_csv(folder / "results.csv")
    res["friction"] = res["friction"].astype(object)
    res.loc[1, "friction"] = "abc"
    res.to_csv(folder / "results.csv", index=False)
    refused(["report", folder], "results.csv", "factor column 'friction'", "'abc'")
    assert not (folder / "report.html").exists()
