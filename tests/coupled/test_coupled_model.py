"""coupled_lwr through the model base: simulate, its trace, the closed-chain MJCF export, the CLI."""

from __future__ import annotations

import mujoco
import numpy as np
import pandas as pd
import pytest

from doe.cli import main
from sim_backend import lwr
from sim_backend.coupled import CoupledBackend
from sim_backend.coupled_check import CHAIN_PREFIX
from sim_backend.coupled_method import HOBM_SITE, coupled_torques


def test_simulate_gives_the_responses_and_the_time_history_of_the_method():
    b = CoupledBackend()
    params = {"payload_mass": 25.0, "t_final": 2.25}
    out = b.simulate(params)
    ref = b.run_batch(b.prepare(params), [{}])[0]
    assert out.status == "done" and dict(out.responses) == dict(ref.responses)
    tr = out.extra["trace"]
    res = coupled_torques(params)
    np.testing.assert_array_equal(tr["t"], res.t)
    np.testing.assert_array_equal(tr[[f"tau{i}_hobm" for i in range(1, 7)]].to_numpy(), res.tau)
    np.testing.assert_array_equal(tr[[f"tau{i}" for i in range(1, 7)]].to_numpy(), res.tau_lm)
    # the peaks are at least the trace's, and they are the method's own peaks: those of the same
    # run sampled 25 times more densely (the torques jump at the ramp's corners, where the
    # sample grid falls wherever the motion time puts it)
    fine = coupled_torques({**params, "sample_dt": 0.0002})
    assert tr["hobm_margin"].min() == out.responses["min_hobm_margin"]
    f = np.linalg.norm(tr[["force_hobm_x", "force_hobm_y", "force_hobm_z"]].to_numpy(), axis=1)
    pairs = [("tau1_hobm", out.responses["peak_tau1_hobm"], np.abs(fine.tau[:, 0]).max()),
             ("tau2", out.responses["peak_tau2"], np.abs(fine.tau_lm[:, 1]).max()),
             ("force", out.responses["peak_force_hobm"], np.linalg.norm(fine.force_hobm, axis=1).max())]
    coarse = {"tau1_hobm": tr["tau1_hobm"].abs().max(), "tau2": tr["tau2"].abs().max(), "force": f.max()}
    for name, peak, dense in pairs:
        assert peak >= coarse[name] - 1e-12, name
        # the dense grid comes within 0.2 ms of each corner: a few 1e-3 N*m of the slope there
        assert peak == pytest.approx(dense, abs=0.02), name
    assert abs(coarse["tau1_hobm"] - np.abs(fine.tau[:, 0]).max()) > 0.1  # the grid alone misses the corner


def test_exported_closed_chain_starts_with_the_flange_on_the_payload_point(tmp_path):
    path = CoupledBackend().export_mjcf({"payload_mass": 25.0}, tmp_path / "chain.xml")
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("start").id)
    mujoco.mj_forward(m, d)
    gap = np.linalg.norm(d.site_xpos[m.site(lwr.FLANGE_SITE).id] - d.site_xpos[m.site(CHAIN_PREFIX + HOBM_SITE).id])
    # exact in the compiled spec (1e-16); MJCF text keeps 6 significant digits of qpos
    assert gap < 1e-5
    assert m.body(CHAIN_PREFIX + "hobm_payload").mass[0] == 25.0


def test_doe_simulate_on_the_coupled_study(tmp_path, capsys):
    trace = tmp_path / "trace.csv"
    assert main(["simulate", "studies/coupled_torques.toml", "--set", "mass=25", "--set", "motion_time=2.25",
                 "--set", "base_offset=0", "--trace", str(trace)]) == 0
    lines = dict(line.split()[:2] for line in capsys.readouterr().out.splitlines())
    ref = CoupledBackend().simulate({"payload_mass": 25.0, "t_final": 2.25, "hobm_base": [-2.2, -0.2],
                                     "hobm_height": 0.6})
    assert float(lines["peak_tau_max_hobm"]) == pytest.approx(ref.responses["peak_tau_max_hobm"], abs=1e-3)
    tr = pd.read_csv(trace)
    assert tr["t"].iloc[-1] == pytest.approx(2.25) and "tau1_hobm" in tr.columns
