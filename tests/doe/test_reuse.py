"""Reuse by content (doe.cache): a rerun remakes nothing, a changed input remakes what it enters."""

from __future__ import annotations

import json

import numpy as np
import pytest

from doe import cache
from doe.pipeline import run_study
from doe.runner import _remove_stale_traces

FIT = [("fit = false", "fit = true\nlimit_checks = [{friction = 8.0, mass = 35.0}]\nsolve = \"acceleration\"")]


def _files(out):
    return {str(p.relative_to(out)): p.read_bytes() for p in sorted(out.rglob("*"))
            if p.is_file() and p.name not in ("timings.json", "runs.sqlite", "runs.lock", cache.LEDGER_NAME)}


def test_key_is_content():
    a = cache.key("x", {"b": 1.0, "a": [1, 2]}, np.arange(3.0))
    assert a == cache.key("x", {"a": [1, 2], "b": 1.0}, np.arange(3.0))
    assert a != cache.key("x", {"a": [1, 2], "b": 1.0 + 1e-15}, np.arange(3.0))
    assert a != cache.key("y", {"a": [1, 2], "b": 1.0}, np.arange(3.0))


def test_ledger_is_not_fooled_by_an_edited_or_deleted_file(tmp_path):
    f = tmp_path / "t.csv"
    f.write_text("a\n1\n")
    led = cache.Ledger(tmp_path)
    led.record("t", "k1", [f])
    assert cache.Ledger(tmp_path).fresh("t", "k1")
    assert not cache.Ledger(tmp_path).fresh("t", "k2")
    f.write_text("a\n2\n")
    assert not cache.Ledger(tmp_path).fresh("t", "k1")
    f.unlink()
    assert not cache.Ledger(tmp_path).fresh("t", "k1")


def test_rerun_remakes_nothing_and_every_output_is_byte_identical(write_study, tmp_path):
    path, out = write_study(replace=FIT), tmp_path / "out"
    run_study(path, out=out)
    before = _files(out)
    assert "surrogate.json" in before and "report.html" in before and any(k.startswith("figures/") for k in before)
    s = run_study(path, out=out)
    assert s.runs_simulated == 0
    assert _files(out) == before  # tables, surrogate (its "created" too), figures, report
    notes = " ".join(s.timings["notes"])
    assert "surrogate.json and limit_check.csv kept" in notes and "report.html kept" in notes


def test_changed_results_redraw_the_figures_as_a_fresh_folder_draws_them(write_study, tmp_path):
    out, fresh = tmp_path / "out", tmp_path / "fresh"
    run_study(write_study(replace=FIT), out=out)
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


def test_changed_description_redraws_only_the_report(write_study, tmp_path):
    out = tmp_path / "out"
    run_study(write_study(replace=FIT), out=out)
    old = _files(out)
    changed = write_study(replace=FIT + [('seed = 7', 'seed = 7\ndescription = "a second look"')],
                          name="described.toml")
    s = run_study(changed, out=out)
    new = _files(out)
    assert new["surrogate.json"] == old["surrogate.json"]  # not refitted: same tables, same study hash
    assert "a second look" in new["report.html"].decode()
    assert "report.html kept" not in " ".join(s.timings["notes"])


def test_a_study_that_stops_fitting_leaves_no_old_surrogate(write_study, tmp_path):
    out = tmp_path / "out"
    run_study(write_study(replace=FIT), out=out)
    assert (out / "surrogate.json").exists() and (out / "figures" / "pareto_effects.png").exists()
    run_study(write_study(), out=out)  # fit = false
    for name in ("surrogate.json", "limit_check.csv", "validation.csv"):
        assert not (out / name).exists()
    assert not (out / "figures" / "pareto_effects.png").exists()  # nor its figures
    assert 'id="surface"' not in (out / "report.html").read_text()


def test_an_edited_surrogate_is_refitted(write_study, tmp_path):
    path, out = write_study(replace=FIT), tmp_path / "out"
    run_study(path, out=out)
    good = (out / "surrogate.json").read_bytes()
    (out / "surrogate.json").write_text("{}")
    s = run_study(path, out=out)
    assert "surrogate.json and limit_check.csv kept" not in " ".join(s.timings["notes"])
    a, b = json.loads(good), json.loads((out / "surrogate.json").read_text())
    a.pop("created"), b.pop("created")
    assert a == b


@pytest.mark.parametrize("traces", [True, False])
def test_stale_traces_are_removed(tmp_path, traces):
    t = tmp_path / "traces"
    t.mkdir()
    for name in ("1.csv", "2.csv", "3.csv", "events.csv"):
        (t / name).write_text("t\n0\n")
    _remove_stale_traces(tmp_path, [1, 2] if traces else [], keep_events=traces)
    left = sorted(p.name for p in t.iterdir()) if t.exists() else []
    assert left == (["1.csv", "2.csv", "events.csv"] if traces else [])
