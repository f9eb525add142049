"""``doe run`` on the real cable-lift backend: every output, the simulator's own limits, Dask."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from doe.cli import main
from doe.pipeline import run_study
from doe.runner import run_campaign
from real_study import CRASH_STUDY

CCD = (CRASH_STUDY.replace('name = "crash_ff"', 'name = "e2e_ccd"')
       .replace('type = "full-factorial"\nlevels = {levels}',
                'type = "ccd"\nface = "faced"\ncenter = 1')
       .replace("validation_runs = 0\nfit = false",
                "validation_runs = 6\ntarget = 95.0\nresponse = \"peak_effort\""))


def test_doe_run_writes_every_output_and_true_limits_are_simulator_roots(tmp_path, monkeypatch,
                                                                         capsys):
    (tmp_path / "ccd.toml").write_text(CCD)
    monkeypatch.chdir(tmp_path)
    assert main(["run", "ccd.toml", "--quiet", "--workers", "2"]) == 0
    out = tmp_path / "reports" / "e2e_ccd"
    for name in ("design.csv", "results.csv", "validation.csv", "limit_check.csv",
                 "surrogate.json", "study.json", "timings.json", "runs.sqlite"):
        assert (out / name).exists(), name
    res = pd.read_csv(out / "results.csv")
    assert len(res) == 8 + 6 + 1 and (res.status == "done").all()

    sur = json.loads((out / "surrogate.json").read_text())
    assert sur["validation"]["n"] == 6
    study = json.loads((out / "study.json").read_text())
    assert sur["study_hash"] == study["study_hash"]

    checks = pd.read_csv(out / "limit_check.csv")
    assert len(checks) == 25  # default: a 5 x 5 grid over (friction, mass)
    assert list(checks.columns[:2]) == ["friction", "mass"]
    assert checks.error.tolist() == pytest.approx((checks.surrogate_limit - checks.true_limit).tolist())
    # an "inside" true limit is a root of the simulator: simulate there and find the target
    from sim_backend.registry import get_backend

    b = get_backend("cable_lift_hobm")
    prep = b.prepare(study["study"]["fixed"])
    inside = checks[checks.true_status == "inside"]
    assert len(inside) >= 1
    pts = [{"friction": r.friction, "payload_mass": r.mass, "acceleration": r.true_limit}
           for r in inside.itertuples()]
    for o in b.run_batch(prep, pts, nthread=2):
        assert o.responses["peak_effort"] == pytest.approx(95.0, abs=1e-3)

    t = json.loads((out / "timings.json").read_text())
    # each distinct point simulated once: limit evaluations at the range ends reuse design runs
    import sqlite3

    con = sqlite3.connect(out / "runs.sqlite")
    (stored,) = con.execute("SELECT COUNT(*) FROM runs").fetchone()
    con.close()
    assert t["runs_simulated"] == stored < 15 + 6 + checks.evaluations.sum()
    assert t["steps_simulated"] > 0 and t["workers"] == 2


def test_dask_on_127_0_0_1_gives_the_same_results_as_local_threads(tmp_path):
    distributed = pytest.importorskip("distributed")
    study = tmp_path / "ff.toml"
    study.write_text(CRASH_STUDY.format(levels=3))
    run_campaign(study, out=tmp_path / "local", workers=2)  # the reference table
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  protocol="tcp://", host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        s = run_study(study, out=tmp_path / "dask", executor="dask",
                      scheduler=cluster.scheduler_address)
    assert s.runs_simulated == 27 and s.timings["executor"] == "dask"
    assert ((tmp_path / "dask" / "results.csv").read_bytes()
            == (tmp_path / "local" / "results.csv").read_bytes())
