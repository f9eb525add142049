"""No stale output: a changed study run in an old folder
ends with the same files, with the same contents, as the study run in a fresh folder."""

from __future__ import annotations

import json
import shutil
import time

import pytest

from doe.folder.atomic import OutputError, write_text_atomic
from doe.folder.keys import content_key
from doe.folder.manifest import MANIFEST_NAME, Manifest
from doe.pipeline import run_study

#: files whose content legitimately differs between two runs (clock, folder path, run counts)
VOLATILE = {"timings.json", "report.html", "manifest.json", "runs.sqlite", "runs.lock",
            "runs.sqlite-wal", "runs.sqlite-shm"}

BOX_FROM = 'type = "ccd"\nface = "circumscribed"\nalpha = "rotatable"\n'
BOX_TO = 'type = "box-behnken"\n'
FITTED = [("fit = false", "fit = true\ntraces = true")]
TRACED = [("fit = false", "fit = false\ntraces = true")]
CHANGED = [("low = 4.0\nhigh = 12.0", "low = 6.0\nhigh = 16.0"), (BOX_FROM, BOX_TO)]


def snapshot(folder) -> dict[str, bytes]:
    out = {}
    for p in sorted(folder.rglob("*")):
        rel = p.relative_to(folder).as_posix()
        if p.is_file() and rel not in VOLATILE:
            data = p.read_bytes()
            if rel == "surrogate.json":
                doc = json.loads(data)
                doc.pop("created", None)
                data = json.dumps(doc, sort_keys=True).encode()
            if rel.endswith(".svg"):  # matplotlib writes a date and random ids into SVG
                data = b"svg"
            out[rel] = data
    return out


def assert_same_folder(old, fresh):
    a, b = snapshot(old), snapshot(fresh)
    assert sorted(a) == sorted(b)
    different = [n for n in a if a[n] != b[n]]
    assert different == []


@pytest.fixture(scope="module")
def _fitted_once(tmp_path_factory):
    """The FITTED study run whole once, for the tests that start from it to copy."""
    from doe_cases import run_fake_study

    return run_fake_study(tmp_path_factory.mktemp("fitted"), replace=FITTED, name="a.toml", out="old")[1]


def _old_folder(request, tmp_path, first):
    """``tmp_path/old`` as ``first`` run whole into it left it (a copy of the module's FITTED run)."""
    old = tmp_path / "old"
    if first is FITTED:
        # a finished folder is its files: the manifest keys them by content, the run record by
        # the study file's path and text (the copy's next study is another file: the full path)
        shutil.copytree(request.getfixturevalue("_fitted_once"), old, symlinks=True)
    else:
        run_study(request.getfixturevalue("write_study")(replace=first, name="a.toml"), out=old)
    return old


@pytest.mark.parametrize("first, second", [
    pytest.param(FITTED, FITTED + CHANGED, id="fitted-changed-range-and-design"),
    pytest.param(FITTED, [(BOX_FROM, BOX_TO)], id="fit-false-after-fitted"),
    pytest.param(TRACED, TRACED + [("low = 4.0\nhigh = 12.0", "low = 6.0\nhigh = 16.0")],
                 id="traces-same-design-new-range"),
])
def test_changed_study_in_old_folder_equals_fresh_folder(write_study, tmp_path, request, first, second):
    old, fresh = _old_folder(request, tmp_path, first), tmp_path / "fresh"
    assert len(list((old / "traces").glob("*.csv"))) == 15
    b = write_study(replace=second, name="b.toml")
    run_study(b, out=old)
    run_study(b, out=fresh)
    assert_same_folder(old, fresh)
    if second is not FITTED + CHANGED:
        # once more, nothing changed: still the same, nothing simulated
        assert run_study(b, out=old).runs_simulated == 0
        assert_same_folder(old, fresh)


def test_folder_from_before_the_manifest_is_refused_and_left_as_it_is(write_study, tmp_path):
    old = tmp_path / "old"
    # the ownership rule reads the manifest, before any step: the old folder needs no report
    run_study(write_study(replace=FITTED, name="a.toml"), out=old, report=False)
    (old / MANIFEST_NAME).unlink()  # as written by a hobm-doe without manifest: nothing says whose files these are
    (old / "my_notes.txt").write_text("mine")
    before = {p.relative_to(old).as_posix(): p.read_bytes() for p in old.rglob("*") if p.is_file()}
    b = write_study(replace=TRACED + CHANGED, name="b.toml")
    with pytest.raises(OutputError, match="not a hobm-doe output folder"):
        run_study(b, out=old)
    # forced, a file of a name hobm-doe writes is in the way: refused, never replaced
    with pytest.raises(OutputError, match="did not write has a name it writes"):
        run_study(b, out=old, force=True)
    after = {p.relative_to(old).as_posix(): p.read_bytes() for p in old.rglob("*") if p.is_file()}
    assert after == before


def test_a_run_that_stops_half_way_leaves_no_file_of_the_old_study(write_study, tmp_path, request):
    out = _old_folder(request, tmp_path, FITTED)

    def stop(event):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_study(write_study(replace=FITTED + CHANGED, name="b.toml"), out=out, progress=stop)
    left = {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()}
    assert not left & {"surrogate.json", "validation.csv", "limit_check.csv", "results.csv",
                       "report.html"}
    assert not any(n.startswith(("traces/", "figures/")) for n in left)


def test_traces_of_unchanged_runs_are_kept_changed_ones_resimulated(write_study, tmp_path):
    # traces are the simulation step's and the store's: the report has no part in the rule
    out = tmp_path / "out"
    run_study(write_study(replace=TRACED, name="a.toml"), out=out, report=False)

    def stamps():
        return {p.name: p.stat().st_mtime_ns for p in (out / "traces").iterdir()}

    before = stamps()
    # a new target changes the study hash but no design run: every trace stays as it is
    run_study(write_study(replace=TRACED + [("target = 120.0", "target = 110.0")], name="b.toml"), out=out,
              report=False)
    assert stamps() == before and len(before) == 15
    # an edited trace is not reused: its run is simulated again and the trace rewritten
    (out / "traces" / "2.csv").write_text("t,force\n0,0\n")
    s = run_study(write_study(replace=TRACED + [("target = 120.0", "target = 110.0")], name="c.toml"),
                  out=out, report=False)
    assert s.runs_simulated == 1 and (out / "traces" / "2.csv").read_text() != "t,force\n0,0\n"
    assert {n: t for n, t in stamps().items() if n != "2.csv"} == {n: t for n, t in before.items()
                                                                   if n != "2.csv"}


# -- the manifest itself ------------------------------------------------------------------


def test_manifest_freshness_follows_key_and_file(tmp_path):
    write_text_atomic(tmp_path / "results.csv", "a\n1\n")
    man = Manifest(tmp_path, study="s1")
    k = content_key("s1", tmp_path / "results.csv")
    assert not man.is_fresh("results.csv", k)  # unknown until recorded
    man.record("results.csv", k)
    man.save()
    again = Manifest(tmp_path, study="s1")
    assert again.is_fresh("results.csv", k) and not again.is_fresh("results.csv", "other key")
    # rewritten by someone else (same key asked): not fresh any more
    time.sleep(0.01)
    (tmp_path / "results.csv").write_text("a\n2\n")
    assert not Manifest(tmp_path).is_fresh("results.csv", k)


def test_content_key_separates_parts_and_reads_files(tmp_path):
    assert content_key("ab", "c") != content_key("a", "bc")
    assert content_key(b"x") != content_key("x")
    p = tmp_path / "f"
    assert content_key(p) == content_key(tmp_path / "g")  # both missing
    p.write_text("1")
    k1 = content_key(p)
    p.write_text("2")
    assert content_key(p) != k1


def test_save_merges_two_sessions(tmp_path):
    for n in ("a.csv", "b.csv"):
        write_text_atomic(tmp_path / n, n)
    run, report = Manifest(tmp_path, study="s"), Manifest(tmp_path, study="s")
    run.record("a.csv", "ka")
    report.record("b.csv", "kb")
    report.save()
    run.save()
    m = Manifest(tmp_path)
    assert m.key("a.csv") == "ka" and m.key("b.csv") == "kb"


@pytest.mark.parametrize("text", ["", "{", "[]", '{"format": "other"}', "[" * 100_000,
                                  '{"format": "hobm-doe-manifest", "files": {"a": 1}}'],
                         ids=["empty", "brace", "list", "other", "deep", "bad-entry"])
def test_unreadable_manifest_is_empty(tmp_path, text):
    (tmp_path / MANIFEST_NAME).write_text(text)
    write_text_atomic(tmp_path / "results.csv", "x")
    m = Manifest(tmp_path, study="s")
    assert m.entries == {} or m.key("results.csv") is None
    assert m.remove_foreign("s") == []  # unknown: not hobm-doe's, so never removed
    assert (tmp_path / "results.csv").read_text() == "x"
