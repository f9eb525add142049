"""Reuse by content (doe.outputs.Manifest): a rerun remakes nothing, a changed input remakes what it enters."""

from __future__ import annotations

import json
import os
import shutil

import numpy as np
import pytest

from doe.folder.atomic import write_text_atomic
from doe.folder.keys import content_key
from doe.folder.manifest import MANIFEST_NAME, Manifest
from doe.pipeline import run_study

FIT = [("fit = false", "fit = true\nlimit_checks = [{friction = 8.0, mass = 35.0}]\nsolve = \"acceleration\"")]


@pytest.fixture(scope="module")
def _fitted_once(tmp_path_factory):
    """The FIT study's file and its finished folder (report and all), built once for the module."""
    from doe_cases import run_fake_study

    return run_fake_study(tmp_path_factory.mktemp("fitted"), FIT)


@pytest.fixture
def fitted(_fitted_once, tmp_path):
    """``(study path, out)``: a copy of the FIT study's finished folder, as its run left it.

    A finished folder is its files: the manifest keys them by content and the
    run record (doe.rerun) by the study file's path and text, neither by the
    folder's own path, so the copy is what a run of that study into ``out`` writes.
    """
    path, built = _fitted_once
    out = tmp_path / "out"
    shutil.copytree(built, out, symlinks=True)
    return path, out


def _files(out):
    return {str(p.relative_to(out)): p.read_bytes() for p in sorted(out.rglob("*"))
            if p.is_file() and p.name not in ("timings.json", "runs.sqlite", "runs.lock", MANIFEST_NAME)}


def test_key_is_content():
    a = content_key("x", {"b": 1.0, "a": [1, 2]}, np.arange(3.0))
    assert a == content_key("x", {"a": [1, 2], "b": 1.0}, np.arange(3.0))
    assert a != content_key("x", {"a": [1, 2], "b": 1.0 + 1e-15}, np.arange(3.0))
    assert a != content_key("y", {"a": [1, 2], "b": 1.0}, np.arange(3.0))
    # an array is hashed by its bytes, never by numpy's abbreviated print ("...")
    big = np.zeros(5000)
    changed = big.copy()
    changed[2500] = 1e-300
    assert str({"xyz": big}) == str({"xyz": changed})
    assert content_key({"xyz": big}) != content_key({"xyz": changed})
    assert content_key({"xyz": big}) != content_key({"xyz": big.astype(np.float32)})


def test_manifest_is_not_fooled_by_an_edited_or_deleted_file(tmp_path):
    f = tmp_path / "t.csv"
    write_text_atomic(f, "a\n1\n")
    man = Manifest(tmp_path, study="s")
    man.record("t.csv", "k1")
    man.save()
    assert Manifest(tmp_path).is_fresh("t.csv", "k1")
    assert not Manifest(tmp_path).is_fresh("t.csv", "k2")
    st = f.stat()
    f.write_text("a\n2\n")  # same size...
    os.utime(f, ns=(st.st_atime_ns, st.st_mtime_ns))  # ...and the same time stamp: the content tells
    assert not Manifest(tmp_path).is_fresh("t.csv", "k1")
    f.unlink()
    assert not Manifest(tmp_path).is_fresh("t.csv", "k1")


def test_rerun_remakes_nothing_and_every_output_is_byte_identical(fitted):
    path, out = fitted
    before = _files(out)
    assert "surrogate.json" in before and "report.html" in before and any(k.startswith("figures/") for k in before)
    s = run_study(path, out=out)
    assert s.runs_simulated == 0
    assert _files(out) == before  # tables, surrogate (its "created" too), figures, report
    notes = " ".join(s.timings["notes"])
    assert "surrogate.json and limit_check.csv kept" in notes and "report.html kept" in notes


def test_changed_results_redraw_the_figures_as_a_fresh_folder_draws_them(fitted, write_study, tmp_path):
    (_, out), fresh = fitted, tmp_path / "fresh"
    old = _files(out)
    changed = write_study(replace=FIT + [("cruise_speed = 0.6", "cruise_speed = 0.7")], name="changed.toml")
    run_study(changed, out=out)
    run_study(changed, out=fresh)
    new, ref = _files(out), _files(fresh)
    name = "figures/predicted_vs_simulated.png"
    assert new[name] != old[name]  # the cached figure was redrawn...
    assert new[name] == ref[name]  # ...into what a fresh folder draws
    for k in ("results.csv", "validation.csv", "limit_check.csv", "design.csv"):
        assert new[k] == ref[k]
    a, b = (json.loads(d["surrogate.json"]) for d in (new, ref))
    a.pop("created"), b.pop("created")
    assert a == b


def test_changed_description_redraws_only_the_report(fitted, write_study):
    _, out = fitted
    old = _files(out)
    changed = write_study(replace=FIT + [('seed = 7', 'seed = 7\ndescription = "a second look"')],
                          name="described.toml")
    s = run_study(changed, out=out)
    new = _files(out)
    assert new["surrogate.json"] == old["surrogate.json"]  # not refitted: same tables, same study hash
    assert "a second look" in new["report.html"].decode()
    assert "report.html kept" not in " ".join(s.timings["notes"])


def test_a_study_that_stops_fitting_leaves_no_old_surrogate(fitted, write_study):
    _, out = fitted
    assert (out / "surrogate.json").exists() and (out / "figures" / "pareto_effects.png").exists()
    run_study(write_study(), out=out)  # fit = false
    for name in ("surrogate.json", "limit_check.csv", "validation.csv"):
        assert not (out / name).exists()
    assert not (out / "figures" / "pareto_effects.png").exists()  # nor its figures
    assert 'id="surface"' not in (out / "report.html").read_text()


def test_an_edited_surrogate_is_refitted(fitted):
    path, out = fitted
    good = (out / "surrogate.json").read_bytes()
    (out / "surrogate.json").write_text("{}")
    s = run_study(path, out=out, report=False)  # the fit step's rule: the report has no part in it
    assert "surrogate.json and limit_check.csv kept" not in " ".join(s.timings["notes"])
    a, b = json.loads(good), json.loads((out / "surrogate.json").read_text())
    a.pop("created"), b.pop("created")
    assert a == b


@pytest.mark.parametrize("second", [
    pytest.param([("fit = false", "fit = false\ntraces = true"), ("center = 1", "center = 0")], id="fewer-runs"),
    pytest.param([], id="no-traces"),
])
def test_stale_traces_are_removed(write_study, tmp_path, second):
    out = tmp_path / "out"
    # traces are the simulation step's: no report in either run
    run_study(write_study(replace=[("fit = false", "fit = false\ntraces = true")], name="a.toml"), out=out,
              report=False)
    assert sorted(p.name for p in (out / "traces").iterdir()) == sorted(f"{i}.csv" for i in range(1, 16))
    s = run_study(write_study(replace=second, name="b.toml"), out=out, report=False)
    left = sorted(p.name for p in (out / "traces").glob("*.csv")) if (out / "traces").exists() else []
    expected = sorted(f"{i}.csv" for i in range(1, s.runs_total + 1)) if second else []
    assert s.runs_total < 15 or not second
    assert left == expected
    man = Manifest(out)
    assert not [n for n in man.entries if n.startswith("traces/") and not (out / n).exists()]
