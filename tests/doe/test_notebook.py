"""Notebook use: a study from a path, a TOML string or a dict; the run summary as a table."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pandas as pd
import pytest

from doe.errors import StudyError
from doe.runner import RunSummary
from doe.study import load_study

STUDY = Path(__file__).resolve().parents[2] / "studies" / "cable_lift_ccd.toml"


def test_a_study_from_a_path_a_toml_string_or_a_dict_is_the_same_study():
    text = STUDY.read_text(encoding="utf-8")
    hashes = {load_study(src).hash("fingerprint") for src in (STUDY, str(STUDY), text, tomllib.loads(text))}
    assert len(hashes) == 1


def test_a_mistake_in_a_toml_string_names_the_string():
    with pytest.raises(StudyError, match="<string>"):
        load_study("[study]\nname = 'x'\n[[factors]]\nname = 'friction'\n")


def test_run_summary_results_is_results_csv(tmp_path):
    df = pd.DataFrame({"run_id": ["r0", "r1"], "friction": [10.0, 20.0], "peak_effort": [100.0, 110.5],
                       "status": ["done", "done"], "reason": ["", ""]})
    df.to_csv(tmp_path / "results.csv", index=False)
    s = RunSummary(tmp_path, 2, 2, [], {"total": 1.5})
    pd.testing.assert_frame_equal(s.results, pd.read_csv(tmp_path / "results.csv"))
    page = s._repr_html_()
    assert "110.5" in page and "2 design runs" in page
