"""Store integrity: a row that cannot be trusted is simulated again, never
reported; every SQLite error is one line naming runs.sqlite."""

from __future__ import annotations

import json
import os
import sqlite3

import pandas as pd
import pytest

from doe.cli import main
from doe.errors import StoreError
from doe.pipeline import run_study
from doe.folder.store import ResultStore, StoredRun, row_checksum


def run(path, out, capsys=None):
    code = main(["run", str(path), "--out", str(out), "--quiet"])
    return code


@pytest.fixture
def finished(write_study, tmp_path):
    """A finished fake campaign and a pristine copy of its results.csv."""
    path, out = write_study(), tmp_path / "out"
    assert run(path, out) == 0
    return path, out, (out / "results.csv").read_bytes()


def edit_row(out, run_id: int, fn, fix_checksum: bool = False) -> None:
    """Apply ``fn`` to the (params, responses) JSON text of design run ``run_id``'s row."""
    res = pd.read_csv(out / "results.csv")
    with sqlite3.connect(out / "runs.sqlite") as db:
        rows = db.execute("SELECT key, params, status, responses, reason, steps, kind FROM runs "
                          "WHERE kind='design'").fetchall()
        target = res.loc[res.run_id == run_id, "friction"].item()
        row = next(r for r in rows if json.loads(r[1])["friction"] == target
                   and json.loads(r[1])["payload_mass"] == res.loc[res.run_id == run_id, "mass"].item()
                   and json.loads(r[1])["acceleration"] == res.loc[res.run_id == run_id,
                                                                   "acceleration"].item())
        key, params, status, responses, reason, steps, kind = row
        params, responses = fn(params, responses)
        checksum = row_checksum(key, params, status, responses, reason, steps, kind) if fix_checksum \
            else db.execute("SELECT checksum FROM runs WHERE key=?", (key,)).fetchone()[0]
        db.execute("UPDATE runs SET params=?, responses=?, checksum=? WHERE key=?",
                   (params, responses, checksum, key))


def one_digit_changed(params, responses):
    d = json.loads(responses)
    text = repr(d["peak_force"])
    i = next(i for i, c in enumerate(text) if c.isdigit() and c != "9")
    changed = text[:i] + str(int(text[i]) + 1) + text[i + 1:]
    return params, responses.replace(text, changed)


@pytest.mark.parametrize("edit, fix, problem", [
    (one_digit_changed, False, "checksum"),
    (lambda p, r: (p, "{}"), False, "checksum"),                                 # response key deleted
    (lambda p, r: (p, "{}"), True, "lack response 'peak_force'"),                # ... checksum redone
    (lambda p, r: (p, r.replace("peak_force", "other")), True, "lack response"),
    (lambda p, r: (p, "{not json"), True, "cannot be decoded"),
    (lambda p, r: (p, '{"peak_force": "12"}'), True, "cannot be decoded"),
    (lambda p, r: ("[1, 2]", r), True, "cannot be decoded"),
])
def test_untrusted_row_is_simulated_again_never_reported(finished, edit, fix, problem):
    path, out, pristine = finished
    edit_row(out, 3, edit, fix_checksum=fix)
    s = run_study(path, out=out)
    assert (out / "results.csv").read_bytes() == pristine
    assert s.runs_simulated == 1
    notes = [n for n in s.timings["notes"] if "runs.sqlite" in n]
    assert len(notes) == 1 and problem in notes[0] and "simulated again" in notes[0]
    # the row was replaced: the next run trusts it and simulates nothing
    assert run_study(path, out=out).runs_simulated == 0


def test_store_from_before_checksums_is_upgraded_and_rows_simulated_once(finished, tmp_path):
    path, out, pristine = finished
    with sqlite3.connect(out / "runs.sqlite") as db:  # make it a schema-1 store, as shipped before
        db.execute("ALTER TABLE runs DROP COLUMN checksum")
        db.execute("UPDATE meta SET value='1' WHERE name='schema'")
        n = db.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
    s = run_study(path, out=out)
    assert s.runs_simulated == 15 and (out / "results.csv").read_bytes() == pristine
    assert any("before checksums" in note for note in s.timings["notes"])
    with sqlite3.connect(out / "runs.sqlite") as db:
        assert db.execute("SELECT value FROM meta WHERE name='schema'").fetchone() == ("2",)
        assert db.execute("SELECT COUNT(*) FROM runs").fetchone()[0] == n
    assert run_study(path, out=out).runs_simulated == 0


def one_line_error(capsys, out) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(out / "runs.sqlite") in err[0] and "Traceback" not in err[0]
    return err[0]


def test_malformed_pages_are_one_line(finished, capsys):
    path, out, _ = finished
    db_path = out / "runs.sqlite"
    with sqlite3.connect(db_path) as db:
        db.execute("PRAGMA wal_checkpoint(TRUNCATE)")
    size = db_path.stat().st_size
    with open(db_path, "r+b") as f:  # keep the 100-byte header, damage every page after the first
        f.seek(4096)
        f.write(os.urandom(size - 4096))
    capsys.readouterr()
    assert run(path, out) == 2
    assert "runs.sqlite" in one_line_error(capsys, out)


def hobm_doe_folder(out):
    """An output folder hobm-doe made (its manifest), before any store: what the store tests replace."""
    out.mkdir()
    (out / "manifest.json").write_text('{"format": "hobm-doe-manifest", "version": 1, "files": {}}')


def test_not_a_database_is_one_line(write_study, tmp_path, capsys):
    out = tmp_path / "out"
    hobm_doe_folder(out)
    (out / "runs.sqlite").write_bytes(b"this is not sqlite at all" * 100)
    assert run(write_study(), out) == 2
    assert "not a database" in one_line_error(capsys, out)
    assert sorted(p.name for p in out.iterdir()) == ["manifest.json", "runs.lock", "runs.sqlite"]


@pytest.mark.parametrize("ddl", [
    "CREATE TABLE runs (a, b)",
    "CREATE TABLE meta (x); CREATE TABLE runs (key, params, status, responses, reason, steps, kind, finished)",
    "CREATE TABLE meta (name TEXT PRIMARY KEY, value TEXT); INSERT INTO meta VALUES ('schema', '7')",
])
def test_another_schema_is_one_line(write_study, tmp_path, capsys, ddl):
    out = tmp_path / "out"
    hobm_doe_folder(out)
    with sqlite3.connect(out / "runs.sqlite") as db:
        db.executescript(ddl)
    assert run(write_study(), out) == 2
    assert "schema" in one_line_error(capsys, out)
    assert not (out / "design.csv").exists()


def test_locked_database_is_one_line(finished, monkeypatch):
    _, out, _ = finished
    monkeypatch.setattr(ResultStore, "timeout", 0.05)
    other = sqlite3.connect(out / "runs.sqlite", isolation_level=None)
    try:
        other.execute("BEGIN EXCLUSIVE")  # another program holds the database: open fails
        with pytest.raises(StoreError) as ei:
            ResultStore(out).open()
        other.execute("ROLLBACK")
        with ResultStore(out) as store:    # ... or it takes the write lock while we run
            other.execute("BEGIN EXCLUSIVE")
            with pytest.raises(StoreError) as ei2:
                store.put_many([StoredRun("k", {"a": 1.0}, "done", {"y": 1.0}, "", 1, "design")])
            other.execute("ROLLBACK")
    finally:
        other.close()
    for e in (ei, ei2):
        msg = str(e.value)
        assert msg.startswith(str(out / "runs.sqlite")) and "locked" in msg and "\n" not in msg
    # the folder lock was released after the failed open
    with ResultStore(out) as store:
        assert store.count() == 15


def test_disk_full_during_a_commit_is_one_line(tmpfs):
    small_disk = tmpfs("512k")
    with ResultStore(small_disk) as store:
        store.put_many([StoredRun("k0", {"a": 0.0}, "done", {"y": 0.0}, "", 1, "design")])
        with open(small_disk / "filler", "wb") as f:  # fill what is left
            st = os.statvfs(small_disk)
            f.write(b"\0" * (st.f_bavail * st.f_frsize))
        rows = [StoredRun(f"k{i}", {"a": float(i)}, "done", {"y": float(i)}, "x" * 2000, 1, "design")
                for i in range(1, 200)]
        with pytest.raises(StoreError) as ei:
            store.put_many(rows)
        # the failed transaction left nothing half-written: the committed row is still there
        assert set(store.get_many(["k0", "k1"])) == {"k0"}
    msg = str(ei.value)
    assert msg.startswith(str(small_disk / "runs.sqlite")) and "full" in msg and "\n" not in msg
