"""The output folder is hobm-doe's own: no link inside it is followed, no file of the user's is
replaced or deleted, and a folder that is not a hobm-doe folder is refused unless forced."""

from __future__ import annotations

import json
import os

import pytest

from doe.errors import StoreError
from doe.folder.atomic import OutputError, guard_folder, remove_file, write_text_atomic
from doe.folder.manifest import MANIFEST_NAME
from doe.folder.store import FolderLock
from folder_checks import one_line, tree

TRACED = [("fit = false", "fit = false\ntraces = true")]
CHANGED = [("low = 4.0\nhigh = 12.0", "low = 6.0\nhigh = 16.0")]


@pytest.fixture
def target(tmp_path):
    """A folder of the user's outside the output folder, with files in it."""
    t = tmp_path / "elsewhere"
    t.mkdir()
    (t / "1.csv").write_text("the user's own 1.csv")
    (t / "limit_map.png").write_bytes(b"\x89PNG the user's")
    (t / "workspace.json").write_text('{"mine": true}')
    return t


@pytest.fixture
def finished(write_study, tmp_path, doe):
    out = tmp_path / "out"
    study = write_study(replace=TRACED, name="a.toml")
    code, _, err = doe("run", study, "--out", out, "--quiet")
    assert code == 0, err
    return study, out


@pytest.mark.parametrize("sub", ["figures", "traces", "workspace"])
@pytest.mark.parametrize("when", ["new-folder", "finished-folder"])
def test_a_linked_subfolder_is_refused_and_its_target_untouched(write_study, tmp_path, doe, target, sub, when):
    out = tmp_path / "out"
    if when == "finished-folder":
        code, _, err = doe("run", write_study(replace=TRACED, name="a.toml"), "--out", out, "--quiet")
        assert code == 0, err
        if (out / sub).exists():
            os.rename(out / sub, tmp_path / f"{sub}.moved")
    else:
        out.mkdir()
    (out / sub).symlink_to(target, target_is_directory=True)
    before, folder_before = tree(target), tree(out)
    study = write_study(replace=TRACED + CHANGED, name="b.toml")
    for args in (["run", study, "--out", out, "--quiet"], ["run", study, "--out", out, "--quiet", "--force"],
                 ["design", study, "--out", out], ["report", out]):
        code, _, err = doe(*args)
        line = one_line(err)
        assert code == 2 and f"{out / sub}: refused, a symbolic link inside the output folder" in line, line
    assert tree(target) == before  # nothing written, nothing deleted through the link
    assert tree(out) == folder_before


@pytest.mark.parametrize("command", ["run", "design"])
def test_a_linked_lock_file_keeps_its_target(write_study, tmp_path, doe, command):
    out = tmp_path / "out"
    out.mkdir()
    (out / MANIFEST_NAME).write_text('{"format": "hobm-doe-manifest", "version": 1, "files": {}}')
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    (out / "runs.lock").symlink_to(victim)
    code, _, err = doe(command, write_study(), "--out", out, *(["--quiet"] if command == "run" else []))
    assert code == 2 and "runs.lock" in one_line(err)
    assert victim.read_text() == "precious"


def test_the_lock_never_opens_through_a_link(tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "runs.lock").symlink_to(victim)
    for create in (True, False):
        with pytest.raises(StoreError, match="the lock file is a symbolic link"):
            FolderLock(tmp_path / "out", create=create).acquire()
    assert victim.read_text() == "precious"


def test_a_link_made_during_a_session_is_never_written_or_deleted_through(tmp_path, target):
    out = guard_folder(tmp_path / "out")
    out.mkdir()
    (out / "figures").symlink_to(target, target_is_directory=True)
    before = tree(target)
    with pytest.raises(OutputError, match="symbolic link inside the output folder"):
        write_text_atomic(out / "figures" / "limit_map.png", "drawn")
    with pytest.raises(OutputError, match="symbolic link inside the output folder"):
        remove_file(out / "figures" / "limit_map.png", out)
    (out / "results.csv").symlink_to(target / "1.csv")
    with pytest.raises(OutputError, match="symbolic link inside the output folder"):
        remove_file(out / "results.csv", out)
    assert tree(target) == before


def test_the_users_files_in_a_hobm_doe_folder_are_never_deleted(finished, write_study, doe):
    _, out = finished
    mine = {"figures/myplot.png": b"\x89PNG mine", "traces/mydata.csv": b"t,x\n0,1\n",
            "workspace/my.json": b'{"mine": 1}', "surrogate_mine.json": b"{}", "notes.txt": b"mine"}
    for name, data in mine.items():
        (out / name).parent.mkdir(exist_ok=True)
        (out / name).write_bytes(data)
    # a changed study: every file of the old one goes, the user's stay
    code, _, err = doe("run", write_study(replace=TRACED + CHANGED + [("fit = false", "fit = true")], name="c.toml"),
                       "--out", out, "--quiet")
    assert code == 0, err
    code, _, err = doe("run", write_study(replace=[("center = 1", "center = 2")], name="d.toml"),
                       "--out", out, "--quiet")  # no traces now: the run's traces go, the user's stays
    assert code == 0, err
    assert not (out / "traces" / "1.csv").exists()
    for name, data in mine.items():
        assert (out / name).read_bytes() == data, name


def test_a_folder_that_is_not_hobm_does_is_refused_unless_forced(write_study, tmp_path, doe):
    out = tmp_path / "mine"
    (out / "figures").mkdir(parents=True)
    (out / "figures" / "myplot.png").write_bytes(b"\x89PNG mine")
    (out / "thesis.tex").write_text("\\documentclass{article}")
    before = tree(out)
    study = write_study(replace=TRACED)
    for command in ("run", "design"):
        code, _, err = doe(command, study, "--out", out, *(["--quiet"] if command == "run" else []))
        line = one_line(err)
        assert code == 2 and line.endswith(f"{out}: refused, the folder is not empty and is not a hobm-doe output "
                                           "folder (no manifest.json; it holds 'figures' and 1 more); give a new "
                                           "or empty folder, or --force to write beside its files (none of them "
                                           "is replaced or deleted)"), line
        assert tree(out) == before
    code, _, err = doe("run", study, "--out", out, "--quiet", "--force")
    assert code == 0, err
    assert (out / "results.csv").is_file() and (out / "report.html").is_file()
    for name, digest in before.items():
        assert tree(out)[name] == digest, name
    # the folder is hobm-doe's now: the same command again needs no --force, and keeps the user's files
    code, _, err = doe("run", write_study(replace=TRACED + CHANGED, name="b.toml"), "--out", out, "--quiet")
    assert code == 0, err
    assert all(tree(out)[name] == digest for name, digest in before.items())


@pytest.mark.parametrize("name", ["results.csv", "runs.sqlite", "runs.lock", "surrogate_mine.json", MANIFEST_NAME])
def test_forced_a_file_of_the_users_with_a_name_hobm_doe_writes_is_refused(write_study, tmp_path, doe, name):
    out = tmp_path / "mine"
    (out / name).parent.mkdir(parents=True, exist_ok=True)
    (out / name).write_bytes(b"the user's, not hobm-doe's")
    before = tree(out)
    code, _, err = doe("run", write_study(replace=TRACED), "--out", out, "--quiet", "--force")
    line = one_line(err)
    assert code == 2 and f"{out / name}: refused, a file hobm-doe did not write has a name it writes" in line, line
    assert tree(out) == before


def test_a_crafted_manifest_cannot_name_a_file_outside(finished, write_study, doe, tmp_path):
    _, out = finished
    victim = tmp_path / "victim.csv"
    victim.write_text("precious")
    doc = json.loads((out / MANIFEST_NAME).read_text())
    entry = next(iter(doc["files"].values()))
    for name in ("../victim.csv", str(victim), "traces/../../victim.csv"):
        doc["files"][name] = dict(entry, study="another")
    (out / MANIFEST_NAME).write_text(json.dumps(doc))
    code, _, err = doe("run", write_study(replace=TRACED + CHANGED, name="b.toml"), "--out", out, "--quiet")
    assert code == 0, err
    assert victim.read_text() == "precious"


def test_a_folder_with_only_another_programs_database_is_left_alone(write_study, tmp_path, doe):
    out = tmp_path / "out"
    out.mkdir()
    (out / "runs.sqlite").write_bytes(b"another program's data")
    code, _, err = doe("run", write_study(), "--out", out, "--quiet")
    assert code == 2 and "not a hobm-doe output folder" in one_line(err)
    assert sorted(p.name for p in out.iterdir()) == ["runs.sqlite"]
    assert (out / "runs.sqlite").read_bytes() == b"another program's data"


@pytest.mark.parametrize("name", ["figures/limit_map.png", "traces/1.csv"])
def test_forced_a_users_file_in_a_subfolder_is_never_replaced(write_study, tmp_path, doe, name):
    out = tmp_path / "mine"
    (out / name).parent.mkdir(parents=True)
    (out / name).write_bytes(b"the user's, not hobm-doe's")
    study = write_study(replace=TRACED + [("fit = false", "fit = true")])
    code, _, err = doe("run", study, "--out", out, "--quiet", "--force")
    if code != 0:  # refused when a write reaches it, in one line
        assert code == 2 and f"{out / name}: refused, a file hobm-doe did not write" in one_line(err)
    assert (out / name).read_bytes() == b"the user's, not hobm-doe's"
    # and in every later session too: the manifest lists it as the user's
    code, _, err = doe("run", study, "--out", out, "--quiet")
    assert (out / name).read_bytes() == b"the user's, not hobm-doe's"


def test_a_file_of_a_hobm_doe_name_put_into_a_finished_folder_is_never_replaced(write_study, tmp_path, doe):
    out = tmp_path / "out"
    code, _, err = doe("run", write_study(name="a.toml"), "--out", out, "--quiet")  # no traces
    assert code == 0, err
    mine = {"traces/3.csv": b"t,x\n0,1\n", "surrogate_mine.json": b"{}", "torques.csv": b"mine"}
    for name, data in mine.items():
        (out / name).parent.mkdir(exist_ok=True)
        (out / name).write_bytes(data)
    # this run would write traces/3.csv: the user's file there is refused, never replaced
    code, _, err = doe("run", write_study(replace=TRACED, name="b.toml"), "--out", out, "--quiet")
    line = one_line(err)
    assert code == 2 and f"{out / 'traces' / '3.csv'}: refused, a file hobm-doe did not write" in line, line
    for name, data in mine.items():
        assert (out / name).read_bytes() == data, name


def test_a_run_stopped_half_way_is_taken_up_by_the_same_command(write_study, tmp_path):
    from doe.pipeline import run_study

    out = tmp_path / "out"
    study = write_study(replace=TRACED)

    def stop(event):
        raise KeyboardInterrupt  # after some traces were written, before they are recorded

    with pytest.raises(KeyboardInterrupt):
        run_study(study, out=out, progress=stop)
    s = run_study(study, out=out)
    assert s.runs_total == 15 and len(list((out / "traces").glob("*.csv"))) == 15
