"""Campaigns on the fake backend: stored numbers, resume, staleness, locking, failures, traces, Dask."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from doe.cli import main
from doe.errors import StoreError
from doe.pipeline import run_study
from doe.folder.claim import claim_folder
from doe.folder.store import ResultStore
from doe.study import load_study
from fakebackend import FakeBackend


def run(path, out, *extra):
    return main(["run", str(path), "--out", str(out), "--quiet", *extra])


def test_results_hold_the_backend_numbers_bit_for_bit(write_study, tmp_path):
    out = tmp_path / "out"
    assert run(write_study(), out) == 0
    res = pd.read_csv(out / "results.csv")
    design = pd.read_csv(out / "design.csv")
    assert list(res.columns) == ["run_id", "friction", "mass", "acceleration", "peak_force",
                                 "status", "reason"]
    assert res.run_id.tolist() == list(range(1, 16))  # 2^3 + 2*3 + 1
    pd.testing.assert_frame_equal(res[["run_id", "friction", "mass", "acceleration"]],
                                  design[["run_id", "friction", "mass", "acceleration"]])
    for r in res.itertuples():
        assert r.peak_force == FakeBackend.force(r.friction, r.mass, r.acceleration, 0.6)
    assert not (out / "validation.csv").exists()  # fit = false: no surrogate to validate
    t = json.loads((out / "timings.json").read_text())
    assert set(t["phases"]) >= {"import", "design", "simulate", "fit", "report"}
    assert t["runs_simulated"] == 15 and t["steps_simulated"] == 15 * 1000 and t["seed"] == 7


def test_rerun_simulates_nothing_and_rewrites_identical_results(write_study, tmp_path):
    path, out = write_study(), tmp_path / "out"
    run(path, out)
    first = (out / "results.csv").read_bytes()
    s = run_study(path, out=out)
    assert s.runs_simulated == 0
    assert (out / "results.csv").read_bytes() == first


def test_changed_fixed_parameter_never_reuses_stale_runs(write_study, tmp_path):
    out = tmp_path / "out"
    run(write_study(), out)
    s = run_study(write_study(replace=[("cruise_speed = 0.6", "cruise_speed = 0.7")]), out=out)
    assert s.runs_simulated == 15
    res = pd.read_csv(out / "results.csv")
    for r in res.itertuples():
        assert r.peak_force == FakeBackend.force(r.friction, r.mass, r.acceleration, 0.7)


def test_changed_range_gives_the_results_of_a_fresh_folder(write_study, tmp_path):
    out, fresh = tmp_path / "out", tmp_path / "fresh"
    run(write_study(), out)
    changed = write_study(replace=[("high = 12.0", "high = 14.0")], name="changed.toml")
    s = run_study(changed, out=out)
    # only the points that really are the same (the factorial points at friction = 4) are reused
    assert s.runs_simulated == 15 - 4
    run_study(changed, out=fresh)
    assert (out / "results.csv").read_bytes() == (fresh / "results.csv").read_bytes()


def test_second_run_on_a_locked_folder_is_refused(write_study, tmp_path, capsys):
    out = tmp_path / "out"
    claim_folder(out)  # as a live doe run does before it takes the store
    with ResultStore(out):
        assert run(write_study(), out) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith("doe run: error: ") and "another doe run" in err
        assert "\n" not in err
        with pytest.raises(StoreError):
            ResultStore(out).open()
    assert run(write_study(), out) == 0  # released on close


def test_failed_runs_are_recorded_and_the_campaign_goes_on(write_study, tmp_path):
    out = tmp_path / "out"
    path = write_study(replace=[("[trajectory]", "[model]\nfail_above = 2.9\n[trajectory]")])
    s = run_study(path, out=out)
    res = pd.read_csv(out / "results.csv", keep_default_na=False, na_values=[""])
    failed = res[res.acceleration > 2.9]
    assert len(failed) == 5 and (failed.status == "failed").all()
    assert failed.reason.str.startswith("diverged").all() and failed.peak_force.isna().all()
    assert (res[res.acceleration <= 2.9].status == "done").all()
    assert [f["run_id"] for f in s.runs_failed] == failed.run_id.tolist()


def test_traces_are_written_for_every_design_run(write_study, tmp_path):
    out = tmp_path / "out"
    path = write_study(replace=[("fit = false", "fit = false\ntraces = true")])
    run_study(path, out=out)
    names = sorted(p.name for p in (out / "traces").iterdir())
    assert names == sorted(f"{i}.csv" for i in range(1, 16))
    tr = pd.read_csv(out / "traces" / "3.csv")
    res = pd.read_csv(out / "results.csv")
    assert tr.force.max() == pytest.approx(res.peak_force[2])
    (out / "traces" / "3.csv").unlink()
    s = run_study(path, out=out)
    assert s.runs_simulated == 1 and (out / "traces" / "3.csv").exists()


def test_study_loader_defaults(write_study):
    s = load_study(write_study())
    assert s.output.as_posix() == "reports/fake_ccd" and s.model == "fake_hobm"
    assert s.design.options["center"] == (1, 0) and s.analysis.solve == "acceleration"
    # a 5 x 5 grid over (friction, mass), ends included, friction slowest
    checks = s.analysis.limit_checks
    assert len(checks) == 25 and checks[0] == {"friction": 4.0, "mass": 20.0}
    assert checks[1] == {"friction": 4.0, "mass": 27.5} and checks[-1] == {"friction": 12.0, "mass": 50.0}
    assert sorted({p["friction"] for p in checks}) == [4.0, 6.0, 8.0, 10.0, 12.0]
    assert s.fixed == {"cruise_speed": 0.6} and s.factor("mass").parameter == "payload_mass"
    with pytest.raises(Exception):
        s.seed = 3  # frozen


def test_dask_cluster_gives_identical_results(write_study, tmp_path):
    distributed = pytest.importorskip("distributed")
    path = write_study()
    run_study(path, out=tmp_path / "local", batch_size=4)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, protocol="tcp://",
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        s = run_study(path, out=tmp_path / "dask", executor="dask",
                      scheduler=cluster.scheduler_address, batch_size=3)
    assert s.timings["executor"] == "dask" and s.runs_simulated == 15
    assert ((tmp_path / "dask" / "results.csv").read_bytes()
            == (tmp_path / "local" / "results.csv").read_bytes())


def test_dask_without_scheduler_is_refused_before_any_folder(write_study, tmp_path, capsys):
    out = tmp_path / "out"
    assert run(write_study(), out, "--backend", "dask") == 2
    assert "--scheduler" in capsys.readouterr().err
    assert not out.exists()
