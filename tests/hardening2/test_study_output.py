"""A study file names a folder under the current one: never an absolute path nor one out through '..'."""

from __future__ import annotations

import pytest

from folder_checks import one_line


@pytest.mark.parametrize("output", ["/", "/tmp/elsewhere", "../../..", "reports/../../x", "a/..", "//server/share"])
def test_a_study_output_outside_the_current_folder_is_refused(write_study, doe, tmp_path, monkeypatch, output):
    monkeypatch.chdir(tmp_path)
    study = write_study(replace=[('seed = 7', f'seed = 7\noutput = "{output}"')])
    before = sorted(p.name for p in tmp_path.parent.iterdir())
    code, out, err = doe("design", study)
    line = one_line(err)
    assert code == 2
    assert str(study) in line and "[study.output]" in line and "relative folder path without '..'" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["study.toml"]
    assert sorted(p.name for p in tmp_path.parent.iterdir()) == before


def test_a_relative_study_output_is_written_under_the_current_folder(write_study, doe, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    study = write_study(replace=[('seed = 7', 'seed = 7\noutput = "results/./fake"')])
    code, out, err = doe("design", study)
    assert code == 0, err
    assert (tmp_path / "results" / "fake" / "design.csv").is_file()


def test_an_absolute_out_on_the_command_line_is_the_users_choice(write_study, doe, tmp_path):
    code, out, err = doe("design", write_study(), "--out", tmp_path / "abs")
    assert code == 0, err
    assert (tmp_path / "abs" / "design.csv").is_file()
