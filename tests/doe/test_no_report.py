"""``doe run --no-report``: the same tables as a full run, no report, and never a stale one left standing."""

from __future__ import annotations

import json
import shutil

import pytest

from doe.cli import main
from doe.folder.manifest import MANIFEST_NAME
from doe.pipeline import run_study

FIT = [("fit = false", "fit = true\nlimit_checks = [{friction = 8.0, mass = 35.0}]\nsolve = \"acceleration\"")]
#: what a run writes for itself (times, locks, the store's pages), not a result
_OWN = ("timings.json", "runs.sqlite", "runs.lock", MANIFEST_NAME)


def _tables(out):
    files = {str(p.relative_to(out)): p.read_bytes() for p in sorted(out.rglob("*"))
             if p.is_file() and p.name not in _OWN and p.name != "report.html" and p.parent.name != "figures"}
    for name in [n for n in files if n.endswith(".json")]:
        doc = json.loads(files[name])
        doc.pop("created", None)  # when and where it was written, not what it says
        files[name] = doc
    return files


def _figures(out):
    return {p.name: p.read_bytes() for p in sorted((out / "figures").glob("*"))}


@pytest.fixture(scope="module")
def full(tmp_path_factory):
    """The fitted study's file and the folder of a full run of it (report and all), built once.

    The first test reads the folder; the second copies it: a run record keys on the study file's
    path and bytes and on the folder's files, not on the folder's own path (doe/rerun.py), so
    a copy run from the same study file is the folder run again in place.
    """
    from doe_cases import run_fake_study

    return run_fake_study(tmp_path_factory.mktemp("no_report"), FIT, out="full")


def test_no_report_writes_the_full_runs_tables_and_doe_report_draws_its_figures(full, tmp_path, capsys):
    path, full = full
    bare = tmp_path / "bare"
    assert main(["run", str(path), "--out", str(bare), "--quiet", "--no-report"]) == 0
    said = capsys.readouterr().out
    assert f"doe report {bare}" in said and "report:" not in said.replace("no report drawn", "")
    assert not (bare / "report.html").exists() and not (bare / "figures").exists()
    # the report is a view of the tables: leaving it out changes none of them
    assert _tables(bare) == _tables(full)
    assert main(["report", str(bare)]) == 0
    assert (bare / "report.html").is_file()
    assert _figures(bare) == _figures(full)


def test_a_stale_report_is_removed_and_the_next_full_run_draws_it_again(full, write_study, tmp_path, capsys):
    path, full = full
    out = tmp_path / "out"
    shutil.copytree(full, out)  # a full run of `path` into out (the fixture's docstring)
    assert (out / "report.html").is_file()
    # an unchanged folder keeps its report: it is still the report of these files
    s = run_study(path, out=out, report=False)
    assert (out / "report.html").is_file() and s.runs_simulated == 0
    changed = write_study(replace=FIT + [("target = 120.0", "target = 110.0")], name="b.toml")
    run_study(changed, out=out, report=False)
    assert not (out / "report.html").exists() and not list(out.glob("figures/*"))
    # no run record was left: the full run does not take the folder for finished
    s = run_study(changed, out=out)
    assert (out / "report.html").is_file()
    assert not any(n.startswith("nothing to do") for n in s.timings["notes"])


@pytest.mark.parametrize("flags, shown", [([], "results.csv and report.html show"),
                                          (["--no-report"], "results.csv shows")])
def test_a_fit_that_fails_points_to_the_files_that_exist(write_study, tmp_path, capsys, flags, shown):
    """Every run failed: the error names where the runs are shown, and only files that are there."""
    path = write_study(replace=FIT + [("[trajectory]", "[model]\nfail_above = 0.0\n[trajectory]")])
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--quiet", *flags]) == 1
    err = capsys.readouterr().err
    assert f"{shown} every run and why it failed" in err
    assert (out / "report.html").is_file() == (not flags)
