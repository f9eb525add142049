"""The coupled LWR + HOBM model held to truths from outside the code under test."""

from __future__ import annotations

import math
import re
from pathlib import Path

import mujoco
import numpy as np
import pandas as pd
import pytest

from doe.errors import ParameterError
from sim_backend import coupled_check, coupled_method, lwr
from sim_backend.registry import get_backend
from mj_energy import energy

ROOT = Path(__file__).resolve().parents[2]
G = 9.81


# ---------------------------------------------------------------- independent DH helpers
def _t_dh(theta, a, d, alpha):
    ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st],
                     [0, sa, ca, d], [0, 0, 0, 1.0]])


def _frames(theta):
    out = [np.eye(4)]
    for th, (a, d, alpha) in zip(theta, lwr.DH):
        out.append(out[-1] @ _t_dh(th, a, d, alpha))
    return out


def _coms(theta):
    """World centres of mass from Table 3 read in the joint frame (README): origin at
    frame i-1, turned by theta_i, y along -x of the turned frame, z along the joint axis."""
    frames = _frames(theta)
    coms = []
    for i in range(6):
        rz = np.array([[math.cos(theta[i]), -math.sin(theta[i]), 0], [math.sin(theta[i]), math.cos(theta[i]), 0],
                       [0, 0, 1.0]])
        turned = frames[i][:3, :3] @ rz
        x, y, z = lwr.COM_C[i]
        coms.append(frames[i][:3, 3] + turned @ np.array([-y, x, z]))
    return frames, coms


def _gravity_by_hand(theta):
    frames, coms = _coms(theta)
    tau = np.zeros(6)
    for j in range(6):
        o, z = frames[j][:3, 3], frames[j][:3, 2]
        for i in range(j, 6):
            # the motor holds the weight: tau_j = z . sum (c_i - o) x (m_i g e_z)
            tau[j] += z @ np.cross(coms[i] - o, np.array([0.0, 0.0, lwr.MASS[i] * G]))
    return tau


def _lwr_inverse(theta, qd=None, qdd=None):
    m = lwr.load_lwr_model()
    d = mujoco.MjData(m)
    d.qpos[:] = theta
    d.qvel[:] = 0 if qd is None else qd
    d.qacc[:] = 0 if qdd is None else qdd
    mujoco.mj_inverse(m, d)
    return d.qfrc_inverse.copy()


# ---------------------------------------------------------------- models
def test_lwr_file_is_the_generated_model_and_loads_plainly():
    assert lwr.LWR_XML.read_text() == lwr.mjcf_text()
    m = mujoco.MjModel.from_xml_path(str(ROOT / "sim_backend/models/lwr6/lwr6.xml"))
    assert [m.joint(i).name for i in range(m.njnt)] == list(lwr.JOINTS)
    assert np.allclose(m.body_mass[1 + 1:], lwr.MASS)  # world, base, link1..6
    assert m.opt.gravity[2] == pytest.approx(-G)
    assert not m.dof_damping.any() and not m.dof_frictionloss.any() and not m.dof_armature.any()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_flange_is_dh_frame_6(seed):
    theta = np.random.default_rng(seed).uniform(-np.pi, np.pi, 6)
    m = lwr.load_lwr_model()
    d = mujoco.MjData(m)
    d.qpos[:] = theta
    mujoco.mj_kinematics(m, d)
    t06 = _frames(theta)[-1]
    assert np.allclose(d.site("flange").xpos, t06[:3, 3], atol=1e-12)
    assert np.allclose(d.site("flange").xmat.reshape(3, 3), t06[:3, :3], atol=1e-12)


def test_paper_pose_flange_circle():
    # FACTS.md: radius ~0.763 m at height ~0.271 m as theta1 sweeps
    t, xyz = coupled_method.lwr_path(coupled_method.resolve({}))
    r = np.hypot(xyz[:, 0], xyz[:, 1])
    assert np.ptp(r) < 1e-12 and r[0] == pytest.approx(0.763, abs=5e-4)
    assert np.ptp(xyz[:, 2]) < 1e-12 and xyz[0, 2] == pytest.approx(0.271, abs=5e-4)
    swept = np.unwrap(np.arctan2(xyz[:, 1], xyz[:, 0]))
    assert swept[-1] - swept[0] == pytest.approx(np.deg2rad(80.0), abs=1e-9)


def test_centres_of_mass_lie_on_links_2_and_3():
    _, coms = _coms(np.zeros(6))
    # at theta = 0 links 2 and 3 run along -x; the centres are 0.251 and 0.612 + 0.258 m out
    assert coms[1][0] == pytest.approx(-0.251) and coms[1][2] == pytest.approx(0.1273)
    assert coms[2][0] == pytest.approx(-0.612 - 0.258) and coms[2][2] == pytest.approx(0.1273)


# ---------------------------------------------------------------- dynamics
def test_stretched_arm_gravity_torque_by_levers():
    # theta2 = 0: links 2..6 stretched horizontally along -x; the lever of every mass about
    # joint 2's (horizontal, y-directed) axis is its x distance from the base axis.
    theta = np.array([0.0, 0.0, 0.0, -np.pi / 2, 0.0, 0.0])
    _, coms = _coms(theta)
    tau2 = G * sum(lwr.MASS[i] * (-coms[i][0]) for i in range(1, 6))
    got = _lwr_inverse(theta)
    assert got[1] == pytest.approx(-tau2, rel=1e-12) or got[1] == pytest.approx(tau2, rel=1e-12)
    assert np.allclose(got, _gravity_by_hand(theta), atol=1e-10)


@pytest.mark.parametrize("theta", [lwr.PAPER_POSE, np.array([0.3, -1.1, 0.7, 2.0, -0.4, 1.2])])
def test_rest_torques_are_gravity_by_hand(theta):
    assert np.allclose(_lwr_inverse(theta), _gravity_by_hand(theta), atol=1e-10)


def test_hobm_alone_is_balanced_at_rest():
    v = coupled_method.resolve({"payload_mass": 35.0})
    m = coupled_method.hobm_model(v)
    d = mujoco.MjData(m)
    d.qpos[:] = [0.4, -1.3, 0.3]
    mujoco.mj_inverse(m, d)
    assert np.allclose(d.qfrc_inverse, 0.0, atol=1e-12)


def test_hobm_contribution_vanishes_when_massless_and_is_linear_in_payload():
    r0 = coupled_method.coupled_torques({"payload_mass": 0.0, "hobm_mass_scale": 1e-9})
    assert np.abs(r0.tau - r0.tau_lm).max() < 1e-6
    assert np.abs(r0.tau_lm).max() > 5.0
    d = {m: (lambda r: r.tau - r.tau_lm)(coupled_method.coupled_torques({"payload_mass": m})) for m in (0.0, 20.0, 40.0)}
    assert np.allclose(d[40.0] - d[20.0], d[20.0] - d[0.0], atol=1e-9)


def test_power_balance_of_the_balanced_coupled_system():
    # sum tau . theta' = d/dt (KE_lwr + PE_lwr + KE_hobm); the HOBM's weight is balanced
    v = coupled_method.resolve({"payload_mass": 25.0})
    h = 1e-5
    ml, mh = lwr.load_lwr_model(), coupled_method.hobm_model(v)
    for tk in (0.07, 0.15, 0.9, 1.6, 1.93):
        r = coupled_method.coupled_torques(v, [tk - h, tk, tk + h])
        e = [energy(ml, r.theta[k], r.dtheta[k], True) + energy(mh, r.phi[k], r.dphi[k], False)
             for k in (0, 2)]
        de = (e[1] - e[0]) / (2 * h)
        power = r.tau[1] @ r.dtheta[1]
        assert power == pytest.approx(de, rel=1e-6, abs=1e-6)
        # and the HOBM changes it: without its term the balance fails
        assert abs(r.tau_lm[1] @ r.dtheta[1] - de) > 1e-2 * abs(de)


def test_closed_chain_equations_give_the_same_torques_and_the_sign_of_the_force():
    r = coupled_method.coupled_torques()
    tau, lam = coupled_check.closed_chain_inverse(t=r.t[::8])
    assert np.abs(tau - r.tau[::8]).max() < 1e-9 * np.abs(r.tau).max()
    # the constraint pushes the flange with -F_H: the robot supplies F_H to the HOBM
    assert np.allclose(lam, -r.force_hobm[::8], atol=1e-9)


def test_closed_chain_forward_simulation_tracks_within_1_mm():
    good = coupled_check.simulate_closed_chain()
    assert good.max_flange_error < 1e-3
    # docs/coupled.md states the tracking error to two digits
    doc = (Path(__file__).parents[2] / "docs" / "coupled.md").read_text()
    (mm,) = re.findall(r"tracks the planned flange path within \*\*([\d.]+) mm\*\*", doc)
    assert abs(good.max_flange_error * 1e3 - float(mm)) <= 0.0005
    assert good.constraint_gap.max() < 1e-3
    # feeding the torques without the HOBM's term, the same weak PD misses by more
    bad = coupled_check.simulate_closed_chain(with_hobm=False)
    assert bad.max_flange_error > 10 * good.max_flange_error


# ---------------------------------------------------------------- backend
def test_backend_outputs_and_failures(tmp_path):
    b = get_backend("coupled_lwr")
    p = b.prepare({})
    done, far = b.run_batch(p, [{"payload_mass": 30.0}, {"hobm_base_dx": 1.5}])
    assert done.status == "done" and done.responses["peak_tau1_hobm"] > done.responses["peak_tau1"]
    assert far.status == "failed" and "HOBM" in far.reason and math.isnan(far.responses["peak_tau1"])
    csv, xml = b.write_nominal_outputs(p, tmp_path)
    df = pd.read_csv(csv)
    assert list(df.columns) == ["t"] + [f"tau{i}" for i in range(1, 7)] + [f"tau{i}_hobm" for i in range(1, 7)]
    assert df["t"].iloc[-1] == pytest.approx(2.0)
    m = mujoco.MjModel.from_xml_path(str(xml))
    d = mujoco.MjData(m)
    d.qpos[:] = lwr.PAPER_POSE
    mujoco.mj_inverse(m, d)
    assert np.allclose(d.qfrc_inverse, _gravity_by_hand(lwr.PAPER_POSE), atol=1e-10)
    task = b.task(p)
    assert task["path"]["xyz"].shape == (task["path"]["t"].size, 3)
    assert task["hobm"]["z_range"][0] <= task["path"]["xyz"][0, 2] <= task["hobm"]["z_range"][1]


def test_singular_hobm_placement_fails_with_reason():
    # column 0.15 m outside the middle of the arc: link 2 folds back onto link 1 (r ~ |l1 - l2|)
    b = get_backend("coupled_lwr")
    p = b.prepare({})
    mid = np.array([-0.745014, -0.163941])
    base = mid * (1 + 0.15 / np.linalg.norm(mid))
    (out,) = b.run_batch(p, [{"hobm_base": list(base)}])
    assert out.status == "failed" and "singularity" in out.reason


def test_user_mistakes_are_parameter_errors():
    with pytest.raises(ParameterError, match="unknown parameter 'payload' of model 'coupled_lwr'"):
        coupled_method.resolve({"payload": 3.0})
    with pytest.raises(ParameterError, match="t_final = 0.3 s must exceed 2 tau_blend = 0.4 s"):
        coupled_method.resolve({"t_final": 0.3})


def test_fig9_and_peak_table(tmp_path):
    from doe.report import fig_coupled

    b = get_backend("coupled_lwr")
    csv, _ = b.write_nominal_outputs(b.prepare({}), tmp_path)
    df = pd.read_csv(csv)
    fig = fig_coupled.fig9(df)
    axes = fig.get_axes()
    assert len(axes) == 2 and all("[N" in ax.get_ylabel() for ax in axes) and "[s]" in axes[1].get_xlabel()
    table = fig_coupled.peak_table(df)
    assert table.loc[1, "peak_with [N*m]"] == pytest.approx(np.abs(df["tau1_hobm"]).max())
    assert table.loc[1, "ratio [-]"] > 5  # the HOBM's inertia dominates the base joint
    assert math.isnan(table.loc[6, "ratio [-]"])


def test_large_batches_on_worker_processes_give_the_same_numbers():
    """run_batch spreads big batches over joblib processes: every outcome stays the same, in order."""
    from sim_backend.coupled import PARALLEL_MIN_POINTS, CoupledBackend

    b = CoupledBackend()
    prepared = b.prepare({})
    pts = [{"payload_mass": 10.0 + 0.3 * i, "t_final": 1.5 + 0.01 * i} for i in range(PARALLEL_MIN_POINTS)]
    pts[5] = {"t_final": 0.3}  # refused (t_final <= 2 tau_blend): a failed outcome in its place
    one = b.run_batch(prepared, pts, nthread=1)
    two = b.run_batch(prepared, pts, nthread=2)
    # repr: bit-for-bit floats, and NaN (failed runs) equal to NaN
    assert [(o.status, o.reason, repr(o.responses)) for o in one] == \
           [(o.status, o.reason, repr(o.responses)) for o in two]
    assert two[5].status == "failed" and "run 5" in two[5].reason


def test_lower_side_limit_against_the_simulator(tmp_path):
    """[analysis] side = "lower": the shortest motion time keeping the peak torque at the target.

    The simulator's own limit (root-finding on the model) must put the response
    exactly at the target, with a shorter move exceeding it; the surrogate's
    limit must be the smallest feasible value of its own prediction.
    """
    import pandas as pd

    from doe.runner import run_campaign
    from doe.study import load_study
    from sim_backend.coupled import CoupledBackend

    repo = Path(__file__).parents[2]
    study = tmp_path / "lower.toml"
    text = (repo / "studies" / "coupled_torques.toml").read_text()
    # the plain limit check at its own root tolerance: without the study's [refine], whose
    # checks stop at a tolerance relative to the limit (limits.csv's simulator_tolerance)
    text = text[:text.index("[refine]")] + text[text.index("[execution]"):]
    study.write_text(text.replace("[analysis]", "[analysis]\nvalidation_runs = 0\nlimit_checks = [[25.0, 0.0]]"))
    run_campaign(study, out=tmp_path / "out", workers=1)  # limit_check.csv; no maps, no report
    row = pd.read_csv(tmp_path / "out" / "limit_check.csv").iloc[0]
    assert row.true_status == "inside" and row.surrogate_status == "inside"
    b = CoupledBackend()
    prepared = b.prepare(dict(load_study(study).fixed))
    fixed = {"payload_mass": 25.0, "hobm_base_dx": 0.0}
    at, shorter = b.run_batch(prepared, [{**fixed, "t_final": row.true_limit},
                                         {**fixed, "t_final": row.true_limit - 0.01}])
    assert at.responses["peak_tau_max_hobm"] == pytest.approx(150.0, abs=1e-3)
    assert shorter.responses["peak_tau_max_hobm"] > 150.0
    assert abs(row.surrogate_limit - row.true_limit) < 0.1  # s; the surrogate's own accuracy
