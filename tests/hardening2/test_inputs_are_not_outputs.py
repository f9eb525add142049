"""No command overwrites its own input; an existing output file needs --force (as `doe init` does)."""

from __future__ import annotations

from pathlib import Path

import pytest

from folder_checks import one_line

REPO = Path(__file__).resolve().parents[2]
SETS = ["--set", "friction=8", "--set", "mass=30", "--set", "acceleration=2"]


@pytest.fixture
def table(write_study, tmp_path, doe):
    code, _, err = doe("run", write_study(), "--out", tmp_path / "run", "--quiet")
    assert code == 0, err
    return tmp_path / "run" / "results.csv"


def fit(doe, table, out, *more):
    return doe("fit", table, "--factors", "friction,mass,acceleration", "--response", "peak_force",
               "--out", out, *more)


@pytest.mark.parametrize("force", [[], ["--force"]])
def test_fit_never_writes_over_its_table(doe, table, tmp_path, force):
    before = table.read_bytes()
    (tmp_path / "alias.csv").symlink_to(table)
    for out in (table, tmp_path / "run" / "." / "results.csv", tmp_path / "alias.csv"):
        code, _, err = fit(doe, table, out, *force)
        line = one_line(err)
        assert code == 2 and f"--out {out}: refused, it is this command's input {table}" in line, line
    assert table.read_bytes() == before


def test_fit_onto_another_existing_file_needs_force(doe, table, tmp_path):
    other = tmp_path / "surrogate.json"
    other.write_text("my notes")
    code, _, err = fit(doe, table, other)
    assert code == 2 and f"--out {other}: already exists; pass --force to overwrite it" in one_line(err)
    assert other.read_text() == "my notes"
    code, _, err = fit(doe, table, other, "--force")
    assert code == 0, err
    assert '"kind"' in other.read_text()


@pytest.mark.parametrize("option", ["--trace", "--export-mjcf"])
@pytest.mark.parametrize("force", [[], ["--force"]])
def test_simulate_never_writes_over_its_study_file(write_study, doe, tmp_path, option, force):
    study = write_study()
    before = study.read_bytes()
    code, _, err = doe("simulate", study, *SETS, option, study, *force)
    line = one_line(err)
    assert code == 2 and f"{option} {study}: refused, it is this command's input {study}" in line, line
    assert study.read_bytes() == before


def test_simulate_trace_onto_an_existing_file_needs_force(doe, tmp_path):
    study = tmp_path / "ccd.toml"
    study.write_bytes((REPO / "studies" / "cable_lift_ccd.toml").read_bytes())
    sets = ["--set", "friction=30", "--set", "mass=30", "--set", "acceleration=1.2"]
    trace = tmp_path / "trace.csv"
    trace.write_text("mine")
    code, _, err = doe("simulate", study, *sets, "--trace", trace)
    assert code == 2 and f"--trace {trace}: already exists; pass --force to overwrite it" in one_line(err)
    assert trace.read_text() == "mine"
    code, _, err = doe("simulate", study, *sets, "--trace", trace, "--force")
    assert code == 0, err
    assert trace.read_text().startswith("t,")


def test_trace_and_mjcf_to_one_file_is_refused(write_study, doe, tmp_path):
    both = tmp_path / "both.out"
    code, _, err = doe("simulate", write_study(), *SETS, "--trace", both, "--export-mjcf", both)
    assert code == 2 and "--trace and --export-mjcf are both" in one_line(err)
    assert not both.exists()
