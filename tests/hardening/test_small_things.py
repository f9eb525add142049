"""doe design respects a live run's lock; a duplicate --set is refused."""

from __future__ import annotations

import pytest

from doe.cli import main
from doe.folder.store import LOCK_NAME, FolderLock, ResultStore


def test_design_refuses_a_folder_a_run_holds(write_study, tmp_path, capsys):
    path, out = write_study(), tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 0
    before = (out / "design.csv").read_bytes()
    (out / "design.csv").write_text("kept while the run holds the folder")
    capsys.readouterr()
    with ResultStore(out):  # a live doe run
        assert main(["design", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "another doe run" in err[0] and str(out) in err[0]
    assert (out / "design.csv").read_text() == "kept while the run holds the folder"
    # once the run is over, doe design writes, and releases the lock again
    assert main(["design", str(path), "--out", str(out)]) == 0
    assert (out / "design.csv").read_bytes() == before
    with FolderLock(out):
        pass


def test_design_into_a_new_folder_creates_no_lock(write_study, tmp_path):
    out = tmp_path / "new"
    assert main(["design", str(write_study()), "--out", str(out)]) == 0
    # the manifest marks the folder as hobm-doe's, so that `doe run` takes it next
    assert sorted(p.name for p in out.iterdir()) == ["design.csv", "manifest.json"]
    assert not (out / LOCK_NAME).exists()


@pytest.mark.parametrize("sets", [["friction=10", "friction=12"], ["friction=10", "friction=10"],
                                  ["mass=30", "payload_mass=30", "mass=31"]])
def test_simulate_refuses_a_name_given_twice(write_study, tmp_path, capsys, sets):
    trace = tmp_path / "trace.csv"
    args = ["simulate", str(write_study()), "--trace", str(trace)]
    for s in sets:
        args += ["--set", s]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "twice" in err[0] and sets[0].split("=")[0] in err[0]
    assert not trace.exists()


def test_simulate_refuses_a_factor_and_its_parameter_together(write_study):
    from doe.commands.simulate import point_for
    from doe.errors import ParameterError
    from doe.study import load_study

    study = load_study(write_study())
    with pytest.raises(ParameterError) as ei:
        point_for(study, {"mass": 30.0, "payload_mass": 45.0})
    assert "'payload_mass'" in str(ei.value) and "--set mass" in str(ei.value)
    assert point_for(study, {"mass": 30.0})["payload_mass"] == 30.0
