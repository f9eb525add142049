"""The coupled method's structured evaluation (sim_backend.coupled_dynamics) is MuJoCo's own.

The outside truth is MuJoCo evaluated one state at a time (``mj_inverse``, ``mj_jacSite``,
``mj_jacDot`` per sample, as the method ran before the structure was used). The structure
must reproduce it to rounding at any parameters, and a model it does not fit must be
detected by its probes and evaluated sample by sample instead.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sim_backend import coupled_dynamics as cd
from sim_backend import coupled_method as cm
from sim_backend import lwr
from sim_backend.coupled import corner_result, responses_of


def per_sample(params) -> cm.CoupledResult:
    """The method with every MuJoCo quantity from MuJoCo's own per-sample calls."""
    v = cm.resolve(params)
    t = cm.sample_times(v)
    q, qd, qdd = cm.lwr_trajectory(v, t)
    ml = cm._lwr_model()
    xyz, jl, dxyz, ddxyz, tau_lm = cd.lwr_states(ml, ml.site(lwr.FLANGE_SITE).id, q, qd, qdd)
    from sim_backend import kinematics

    phi1, phi2 = kinematics.check_path(xyz, t, cm.HOBM_L1, cm.HOBM_L2, cm.hobm_base(v), v["hobm_elbow"],
                                       v["min_margin"], what="payload path")
    mh = cm.hobm_model(v)
    hid = mh.site(cm.HOBM_SITE).id
    phi = np.column_stack([phi1, phi2, xyz[:, 2]])
    jh, _ = cd.hobm_jacobians_mujoco(mh, hid, phi, np.zeros_like(phi))
    dphi = np.linalg.solve(jh, dxyz[..., None])[..., 0]
    _, bias = cd.hobm_jacobians_mujoco(mh, hid, phi, dphi)
    ddphi = np.linalg.solve(jh, (ddxyz - bias)[..., None])[..., 0]
    tau_h = cd.hobm_states(mh, phi, dphi, ddphi)
    force = np.linalg.solve(np.swapaxes(jh, 1, 2), tau_h[..., None])[..., 0]
    tau = tau_lm + np.matmul(np.swapaxes(jl, 1, 2), force[..., None])[..., 0]
    return cm.CoupledResult(t, q, qd, qdd, xyz, dxyz, ddxyz, phi, dphi, ddphi, tau_lm, tau_h, force, tau,
                            kinematics.singularity_margin(phi2))


def assert_same(a: cm.CoupledResult, b: cm.CoupledResult, rtol: float = 1e-12) -> None:
    for name in a.__dataclass_fields__:
        x, y = getattr(a, name), getattr(b, name)
        scale = 1.0 + np.abs(y).max()
        assert np.abs(x - y).max() <= rtol * scale, name


@settings(max_examples=25, deadline=None)
@given(mass=st.floats(0.0, 80.0), scale=st.floats(0.1, 4.0), dx=st.floats(-0.3, 0.3), dy=st.floats(-0.15, 0.15),
       t_final=st.floats(0.8, 4.0), tau=st.floats(0.05, 0.35), th2=st.floats(-0.9, -0.7),
       th5=st.floats(1.2, 1.9), th6=st.floats(-3.0, 3.0))
def test_structured_evaluation_is_mujocos_per_sample_evaluation(mass, scale, dx, dy, t_final, tau, th2, th5, th6):
    params = {"payload_mass": mass, "hobm_mass_scale": scale, "hobm_base_dx": dx, "hobm_base_dy": dy,
              "t_final": max(t_final, 2.0 * tau + 0.1), "tau_blend": tau, "theta2": th2, "theta5": th5,
              "theta6": th6}
    try:
        ref = per_sample(params)
    except Exception as exc:  # a path outside the HOBM's reach: the method must refuse it the same way
        with pytest.raises(type(exc)):
            cm.coupled_torques(params)
        return
    assert_same(cm.coupled_torques(params), ref)


def test_the_shipped_study_uses_the_structure_and_its_peaks_are_the_per_sample_ones():
    v = cm.resolve({"payload_mass": 30.0, "t_final": 1.7, "hobm_base_dx": 0.2})
    assert cm._lwr_sweep(tuple(v[f"theta{i}"] for i in range(2, 7))) is not None
    closed, dyn = cm._hobm_structure(cm._hobm_key(v))
    assert closed and dyn is not None
    fast = cm.coupled_torques(v)
    assert_same(fast, per_sample(v))
    got, want = responses_of(fast, corner_result(v)), responses_of(per_sample(v), corner_result(v))
    for key, value in want.items():
        assert got[key] == pytest.approx(value, rel=1e-12, abs=1e-12), key


def _lwr_with(edit) -> mujoco.MjModel:
    spec = mujoco.MjSpec.from_file(str(lwr.LWR_XML))
    edit(spec)
    return spec.compile()


@pytest.mark.parametrize("edit", [
    lambda s: setattr(s.joint("joint1"), "stiffness", [5.0, 0.0, 0.0]),          # a spring on the turning joint
    lambda s: setattr(s.option, "gravity", [1.0, 0.0, -9.81]),       # gravity not along the axis
    lambda s: setattr(s.body("link1"), "quat", [0.70, 0.71, 0.05, 0.0]),  # a tilted joint-1 axis... with gravity
], ids=["spring", "tilted-gravity", "tilted-axis"])
def test_an_lwr_the_rotation_does_not_fit_is_caught_by_the_probes(edit):
    m = _lwr_with(edit)
    assert cd.lwr_sweep(m, m.site(lwr.FLANGE_SITE).id, [0.0, -0.8, 1.6, -3.9, 1.6, 0.0]) is None


def test_damping_on_the_turning_joint_is_part_of_the_lwr_structure():
    """Damping is linear in the rate, which the structure carries (``d``): it must still fit, exactly."""
    m = _lwr_with(lambda s: setattr(s.joint("joint1"), "damping", [3.0, 0.0, 0.0]))
    rest = [0.0, -0.8, 1.6, -3.9, 1.6, 0.0]
    sweep = cd.lwr_sweep(m, m.site(lwr.FLANGE_SITE).id, rest)
    assert sweep is not None and sweep.d[0] == pytest.approx(3.0, rel=1e-12)
    q = np.tile(rest, (50, 1))
    q[:, 0] = np.linspace(-3.0, 3.0, 50)
    qd = np.zeros_like(q)
    qd[:, 0] = np.linspace(-2.0, 1.5, 50)
    qdd = np.zeros_like(q)
    qdd[:, 0] = np.linspace(4.0, -3.0, 50)
    want = cd.lwr_states(m, m.site(lwr.FLANGE_SITE).id, q, qd, qdd)
    for w, g in zip(want, sweep.evaluate(q[:, 0], qd[:, 0], qdd[:, 0])):
        np.testing.assert_allclose(g, w, rtol=0, atol=1e-12 * (1 + np.abs(w).max()))


def test_a_hobm_with_joint_damping_falls_back_to_per_sample_calls_with_the_same_numbers(monkeypatch):
    base = cm.hobm_spec

    def damped(v):
        spec = base(v)
        spec.joint("hobm_phi1").damping = [4.0, 0.0, 0.0]
        return spec

    monkeypatch.setattr(cm, "hobm_spec", damped)
    cm._hobm_model_cached.cache_clear()
    cm._hobm_structure.cache_clear()
    try:
        v = cm.resolve({"payload_mass": 17.0})
        closed, dyn = cm._hobm_structure(cm._hobm_key(v))
        assert closed and dyn is None
        res = cm.coupled_torques(v)
        assert_same(res, per_sample(v))
        # the damping's load is in the fallback's answer: 4 N*m per rad/s on phi1
        undamped = cd.hobm_states(cm._hobm_model_cached(cm._hobm_key(v)), res.phi, 0 * res.dphi, res.ddphi)
        assert np.abs(res.tau_hobm_joints[:, 0] - undamped[:, 0]).max() > 0.1
    finally:
        cm._hobm_model_cached.cache_clear()
        cm._hobm_structure.cache_clear()


def test_hobm_mass_matrix_is_affine_in_cos_and_sin_of_phi2():
    """The structure's premise, from MuJoCo's own mass matrix at many elbow angles."""
    v = cm.resolve({"payload_mass": 35.0, "hobm_mass_scale": 1.7})
    mh = cm.hobm_model(v)
    dyn = cd.hobm_dynamics(mh, 0.3)
    d = mujoco.MjData(mh)
    for phi2 in np.linspace(-3.1, 3.1, 41):
        d.qpos[:] = [0.7, phi2, 0.3]
        mujoco.mj_forward(mh, d)
        m = np.zeros((3, 3))
        mujoco.mj_fullM(mh, d, m)
        np.testing.assert_allclose(dyn.m0 + np.cos(phi2) * dyn.mc + np.sin(phi2) * dyn.ms, m, rtol=0, atol=1e-12)


def test_a_path_beyond_joint_1s_limit_is_evaluated_sample_by_sample():
    """Past its range MuJoCo's inverse dynamics adds the limit's force, which the rotation cannot know."""
    ml = cm._lwr_model()
    hi = float(ml.jnt_range[0][1])
    params = {"theta1_start": hi - 0.1, "theta1_end": hi + 0.6}
    got, want = cm.coupled_torques(params), per_sample(params)
    assert_same(got, want)
    v = cm.resolve(params)
    rotated = cm._lwr_sweep(tuple(v[f"theta{i}"] for i in range(2, 7))).evaluate(
        got.theta[:, 0], got.dtheta[:, 0], got.ddtheta[:, 0])[4]
    assert np.abs(rotated - got.tau_lm).max() > 1.0  # the limit's force: the structure alone would miss it


def test_without_any_structure_the_method_is_mujocos_per_sample_calls(monkeypatch):
    """The fallback branches themselves (a HOBM whose Jacobians and dynamics both failed their probes)."""
    monkeypatch.setattr(cm, "_hobm_structure", lambda key: (False, None))
    monkeypatch.setattr(cm, "_lwr_sweep", lambda pose: None)
    params = {"payload_mass": 33.0, "t_final": 2.4, "hobm_base_dx": -0.15}
    assert_same(cm.coupled_torques(params), per_sample(params), rtol=0.0)
