"""The joints' limit beside the 120 N proxy's on the same grid, and the joints' utilisation over time there.

On a small study with a binding wrist rating (so that the joints' limit lies
inside the range), checked against outside truths: the proxy's limit is the
cable-lift model's own 120 N first crossing (the proxy is ``peak_effort / 120 N``
of the same simulation), found here by an independent ``brentq``; at the joints'
limit the largest utilisation over the cycle is the target (1) to the root's
resolution.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.optimize import brentq

from doe.cli import main
from sim_backend.cable_lift import CableLiftBackend

ROOT = Path(__file__).resolve().parents[2]
WRIST = 14.0  # [N*m]: binding at friction 15 N*m (tests/lwr_cable/test_limits.py)


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    text = (ROOT / "studies" / "cable_lift_lwr.toml").read_text()
    # mass x acceleration at friction 15 N*m, a 14 N*m wrist, 1 s dwell, no validation or refinement,
    # the limits checked at three masses
    text = re.sub(r'(?ms)^\[\[factors\]\]\nname = "friction".*?^$', "", text)
    text = text.replace("[model]\n", "[model]\nfriction = 15.0\n")
    text = re.sub(r"(?m)^rated_torque = .*$", f"rated_torque = [330.0, 330.0, 150.0, {WRIST}, {WRIST}, {WRIST}]",
                  text)
    text = text.replace("validation_runs = 20", "validation_runs = 0\nlimit_checks = [[20.0], [30.0], [40.0]]")
    text = text.replace("dwell = 3.0", "dwell = 1.0")
    text = re.sub(r"(?ms)^\[refine\]$.*?^$", "", text)
    tmp = tmp_path_factory.mktemp("proxy")
    study = tmp / "small.toml"
    study.write_text(text)
    out = tmp / "out"
    assert main(["run", str(study), "--out", str(out), "--quiet"]) == 0
    return out


def _proxy_truth(mass: float) -> float:
    """The cable-lift model's own 120 N acceleration limit at friction 15 N*m (a scan, then brentq)."""
    b = CableLiftBackend()
    params = {"friction": 15.0, "payload_mass": mass, "cruise_speed": 2.0, "dwell": 1.0,
              "column": [0.0, 0.0], "column_height": 2.5, "elbow": "right",
              "start": [1.3, 1.2, 1.0], "end": [2.3, -0.6, 1.0]}

    def excess(a):
        return b.simulate({**params, "acceleration": a}).responses["peak_effort"] - 120.0

    xs = np.linspace(0.6, 2.0, 9)
    vals = [excess(x) for x in xs]
    k = next((i for i, v in enumerate(vals) if v > 0), None)
    if k is None:
        return math.inf
    return brentq(excess, xs[k - 1], xs[k], xtol=1e-7)


def test_the_proxy_limit_is_the_cable_lift_model_s_own_120_N_limit(folder):
    pl = pd.read_csv(folder / "proxy_limits.csv")
    lc = pd.read_csv(folder / "limit_check.csv")
    assert pl["mass"].tolist() == [20.0, 30.0, 40.0]
    # the joints' limit is the limit check's, point for point
    assert np.array_equal(pl["simulator_limit"].to_numpy(), lc["true_limit"].to_numpy())
    for _, r in pl.iterrows():
        truth = _proxy_truth(r["mass"])
        if math.isinf(truth):
            assert r["proxy_status"] == "all_feasible"
        else:
            assert r["proxy_status"] == "inside"
            assert r["proxy_limit"] == pytest.approx(truth, abs=2e-6 * 1.4)
        # the difference as defined: (proxy - joints) / joints, exact where both are inside
        if r["proxy_status"] == "inside" and r["simulator_status"] == "inside":
            assert r["difference_bound"] == "exact"
            assert r["proxy_rel_difference"] == pytest.approx(
                (r["proxy_limit"] - r["simulator_limit"]) / r["simulator_limit"], rel=1e-12)


def test_at_the_joints_limit_the_largest_utilisation_is_the_target(folder):
    tr = pd.read_csv(folder / "limit_trace.csv")
    lc = pd.read_csv(folder / "limit_check.csv").set_index("mass")
    assert tr["mass [kg]"].iloc[0] == 30.0 and tr["limit_status"].iloc[0] == "inside"
    assert tr["acceleration [m/s^2]"].iloc[0] == lc.loc[30.0, "true_limit"]
    u = tr[[f"utilisation{i} [-]" for i in range(1, 7)]].to_numpy()
    # the first crossing of max |tau_i| / rating = 1, to brentq's resolution on the acceleration
    assert u.max() == pytest.approx(1.0, abs=1e-4)
    # the torques are the utilisations times the ratings
    tau = tr[[f"tau{i} [N*m]" for i in range(1, 7)]].to_numpy()
    assert np.allclose(np.abs(tau) / np.array([330.0, 330.0, 150.0, WRIST, WRIST, WRIST]), u, rtol=1e-12)
    # the trace runs through the stop the model names
    assert tr["t [s]"].iloc[-1] > tr["stop_time [s]"].iloc[0]


def test_the_report_sets_both_limits_side_by_side(folder):
    html = (folder / "report.html").read_text()
    assert 'id="utilisation-proxy-limits"' in html
    for fig in ("utilisation_proxy_limits", "utilisation_trace_at_limit"):
        assert (folder / "figures" / f"{fig}.png").is_file()
    pl = pd.read_csv(folder / "proxy_limits.csv")
    d = pl["proxy_rel_difference"].to_numpy(float)
    n_cons, n_unsafe = int(np.sum(d < 0)), int(np.sum(d > 0))
    assert n_cons + n_unsafe > 0  # the 14 N*m wrist binds: the two limits differ somewhere
    if n_cons:
        assert f"conservative at {n_cons}" in html
    if n_unsafe:
        # the sentence's range is the file's, as the report rounds it
        lo, hi = 100 * np.min(d[d > 0]), 100 * np.max(d[d > 0])
        assert f"unsafe at {n_unsafe} (it allows {lo:.3g} % to {hi:.3g} % more)" in html
