"""A study warning is one plain line: ``warning: <file>: [design] ...``, no source file, no code."""

from __future__ import annotations

import re


def test_duplicate_centres_warn_in_one_plain_line(write_study, doe, tmp_path):
    study = write_study(replace=[("center = 1", "center = [1, 1]")])
    code, out, err = doe("design", study, "--out", tmp_path / "out")
    assert code == 0, err
    warned = [line for line in err.splitlines() if line.strip()]
    assert len(warned) == 1, err
    assert warned[0].startswith(f"warning: {study}: [design] center gives 2 centre runs")
    assert ".py" not in err and not re.search(r":\d+: ", err) and "load_study" not in err


def test_doe_run_says_the_warning_once_in_one_plain_line(write_study, doe, tmp_path):
    study = write_study(replace=[("center = 1", "center = [1, 1]")])
    code, out, err = doe("run", study, "--out", tmp_path / "out", "--quiet")
    assert code == 0, err
    warned = [line for line in err.splitlines() if line.strip()]
    assert len(warned) == 1 and warned[0].startswith(f"warning: {study}: [design] center gives 2"), err
    assert "StudyWarning" not in err and ".py" not in err
