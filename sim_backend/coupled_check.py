"""The closed chain: LWR and HOBM in one MuJoCo model, joined at the flange, as a check of the method.

Two cross-checks of :func:`sim_backend.coupled_method.coupled_torques` that use
neither the HOBM's Jacobian inverse nor the transpose mapping: the chain's own
equations of motion solved for the motor torques (:func:`closed_chain_inverse`),
and a forward simulation driven by the computed torques (:func:`simulate_closed_chain`).
:func:`closed_chain_mjcf` writes the chain as MJCF text, posed on the trajectory.
Units: SI throughout (m, rad, s, kg, N, N*m).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import mujoco
import numpy as np

from sim_backend import lwr
from sim_backend.coupled_method import HOBM_JOINTS, HOBM_SITE, coupled_torques, hobm_spec, resolve

#: prefix of the HOBM's element names inside the closed-chain model
CHAIN_PREFIX = "chain/"


def closed_chain_spec(v: Mapping[str, Any]) -> mujoco.MjSpec:
    """LWR + HOBM in one model, the flange joined to the payload point by a ball (connect) constraint.

    The LWR's joints carry ``motor`` actuators ``motor1..6`` (gear 1, unlimited), so
    ``ctrl`` is the joint torque [N*m]. The constraint is site-based (``flange`` to
    ``hobm_payload_point``), so it holds wherever the chain starts.
    """
    spec = mujoco.MjSpec.from_file(str(lwr.LWR_XML))
    spec.modelname = "coupled_lwr_hobm"
    hobm = hobm_spec(v)
    spec.worldbody.add_frame().attach_body(hobm.body("hobm_column"), CHAIN_PREFIX, "")
    spec.add_equality(
        name="flange_payload", type=mujoco.mjtEq.mjEQ_CONNECT, objtype=mujoco.mjtObj.mjOBJ_SITE,
        name1=lwr.FLANGE_SITE, name2=CHAIN_PREFIX + HOBM_SITE,
    )
    for j in lwr.JOINTS:
        spec.add_actuator(name="motor" + j.removeprefix("joint"), target=j,
                          trntype=mujoco.mjtTrn.mjTRN_JOINT, gainprm=[1.0] + [0.0] * 9)
    return spec


def closed_chain_mjcf(params: Mapping[str, Any] | None = None) -> str:
    """The closed chain (:func:`closed_chain_spec`) as self-contained MJCF text.

    Keyframe ``start`` puts the chain on the trajectory at t = 0: the LWR at
    ``theta(0)``, the HOBM at its inverse kinematics of the flange, so that the
    flange and the payload point coincide (the connect constraint holds).
    """
    v = resolve(params or {})
    plan = coupled_torques(v, [0.0])
    spec = closed_chain_spec(v)
    m = spec.compile()
    lq, hq, _, _ = _chain_indices(m)
    qpos = np.array(m.qpos0, dtype=float)
    qpos[lq] = plan.theta[0]
    qpos[hq] = plan.phi[0]
    key = spec.add_key()
    key.name = "start"
    key.qpos = qpos.tolist()
    return spec.to_xml()


def _closed_chain_model(v: Mapping[str, Any], timestep: float = 2e-4, integrator: str = "RK4",
                       solref: tuple[float, float] = (0.001, 1.0)) -> mujoco.MjModel:
    spec = closed_chain_spec(v)
    spec.option.timestep = timestep
    spec.option.integrator = getattr(mujoco.mjtIntegrator, "mjINT_" + integrator.upper())
    spec.equality("flange_payload").solref = list(solref)
    return spec.compile()


def _chain_indices(m: mujoco.MjModel):
    lq = np.array([m.joint(j).qposadr[0] for j in lwr.JOINTS])
    hq = np.array([m.joint(CHAIN_PREFIX + j).qposadr[0] for j in HOBM_JOINTS])
    lv = np.array([m.joint(j).dofadr[0] for j in lwr.JOINTS])
    hv = np.array([m.joint(CHAIN_PREFIX + j).dofadr[0] for j in HOBM_JOINTS])
    return lq, hq, lv, hv


def closed_chain_inverse(params: Mapping[str, Any] | None = None, t=None) -> tuple[np.ndarray, np.ndarray]:
    """LWR torques from the closed chain's own equations of motion, as a cross-check.

    In the one model holding LWR and HOBM, with the planned ``(q, q', q'')`` of all
    nine joints, ``M q'' + c - f_passive = B tau + J_c^T lambda``, where ``B`` puts
    the six motor torques on the LWR's joints, the HOBM's joints get no actuation,
    ``J_c = J_flange - J_payload`` is the connect constraint's Jacobian and
    ``lambda`` its force. The 9x9 system gives ``tau`` and ``lambda`` directly,
    with no HOBM Jacobian inverse nor transpose mapping.

    Returns
    -------
    tau : ndarray of shape (n, 6)
        LWR joint torques [N*m].
    force : ndarray of shape (n, 3)
        Constraint force on the flange, world frame [N] (minus the force on the HOBM).
    """
    v = resolve(params or {})
    plan = coupled_torques(v, t)
    m = _closed_chain_model(v)
    d = mujoco.MjData(m)
    lq, hq, lv, hv = _chain_indices(m)
    fl = m.site(lwr.FLANGE_SITE).id
    hp = m.site(CHAIN_PREFIX + HOBM_SITE).id
    n = plan.t.size
    tau = np.empty((n, 6))
    lam = np.empty((n, 3))
    mm = np.zeros((m.nv, m.nv))
    jf = np.zeros((3, m.nv))
    jp = np.zeros((3, m.nv))
    b = np.zeros((m.nv, 6))
    b[lv, np.arange(6)] = 1.0
    qacc = np.zeros(m.nv)
    for k in range(n):
        d.qpos[lq] = plan.theta[k]
        d.qpos[hq] = plan.phi[k]
        d.qvel[lv] = plan.dtheta[k]
        d.qvel[hv] = plan.dphi[k]
        mujoco.mj_forward(m, d)
        mujoco.mj_fullM(m, d, mm)
        mujoco.mj_jacSite(m, d, jf, None, fl)
        mujoco.mj_jacSite(m, d, jp, None, hp)
        qacc[lv] = plan.ddtheta[k]
        qacc[hv] = plan.ddphi[k]
        rhs = mm @ qacc + d.qfrc_bias - d.qfrc_passive
        sol = np.linalg.solve(np.hstack([b, (jf - jp).T]), rhs)
        tau[k] = sol[:6]
        lam[k] = sol[6:]
    return tau, lam


@dataclass(frozen=True)
class ClosedChainCheck:
    """Forward simulation of the closed chain driven by the computed torques.

    Attributes
    ----------
    t : ndarray (n,)
        Step times [s].
    flange_error : ndarray (n,)
        Distance of the simulated flange from the planned path [m].
    joint_error : ndarray (n,)
        Largest |theta_sim - theta_plan| over the six LWR joints [rad].
    constraint_gap : ndarray (n,)
        Distance between flange and payload point (constraint violation) [m].
    max_flange_error : float
        ``flange_error.max()`` [m].
    feedback : ndarray (n,)
        Largest |PD torque| over the six joints [N*m].
    feedback_ratio : float
        ``max feedback / max |tau - tau_lm|``: the stabilising PD's share relative
        to the HOBM's contribution [-].
    """

    t: np.ndarray
    flange_error: np.ndarray
    joint_error: np.ndarray
    constraint_gap: np.ndarray
    max_flange_error: float
    feedback: np.ndarray
    feedback_ratio: float


def simulate_closed_chain(
    params: Mapping[str, Any] | None = None,
    timestep: float = 2e-4,
    integrator: str = "RK4",
    bandwidth: float = 50.0,
    with_hobm: bool = True,
    record: list | None = None,
) -> ClosedChainCheck:
    """Forward-simulate LWR + HOBM joined at the flange, driven by the computed torques.

    The chain starts on the trajectory (LWR at ``theta(0)``, HOBM from its inverse
    kinematics). Each step the LWR's joints get the feed-forward torques
    ``tau(t_k)`` of :func:`coupled_torques` plus a weak joint PD
    ``K_p (theta_plan - theta) + K_d (theta'_plan - theta')``. The PD is there only
    because the LWR in the paper's pose is open-loop unstable (gravity makes the
    wrist an inverted pendulum, e-folding in about 0.1 s), so that round-off and
    integration errors would grow by ~1e8 over 2 s even with perfect torques; its
    torque is reported so that a check can require it to stay a small fraction of
    the HOBM's contribution. Gains: ``K_p = w^2 diag(M_eff)``, ``K_d = 2 w diag(M_eff)``
    with ``M_eff = M_lwr + J_lm^T (J_H^-T M_H J_H^-1) J_lm`` at t = 0.

    Parameters
    ----------
    timestep : float
        Integration step [s].
    integrator : {"RK4", "implicitfast", "Euler", "implicit"}
    bandwidth : float
        PD bandwidth ``w`` [rad/s]; 0 for pure open loop.
    with_hobm : bool
        Feed forward ``tau`` (True) or ``tau_lm`` without the HOBM's term (False, a
        control experiment: the PD must then carry the HOBM).
    """
    v = resolve(params or {})
    m = _closed_chain_model(v, timestep, integrator)
    d = mujoco.MjData(m)
    nstep = int(round(v["t_final"] / timestep))
    t = np.arange(nstep + 1) * timestep
    plan = coupled_torques(v, t)
    ff = plan.tau if with_hobm else plan.tau_lm
    lq, hq, lv, hv = _chain_indices(m)
    d.qpos[lq] = plan.theta[0]
    d.qpos[hq] = plan.phi[0]
    d.qvel[lv] = plan.dtheta[0]
    d.qvel[hv] = plan.dphi[0]
    mujoco.mj_forward(m, d)
    meff = _effective_inertia(m, d, lv, hv)
    kp = bandwidth**2 * np.diag(meff)
    kd = 2.0 * bandwidth * np.diag(meff)
    fl = m.site(lwr.FLANGE_SITE).id
    hp = m.site(CHAIN_PREFIX + HOBM_SITE).id
    ferr = np.empty(nstep + 1)
    jerr = np.empty(nstep + 1)
    gap = np.empty(nstep + 1)
    fb = np.zeros(nstep + 1)
    for k in range(nstep + 1):
        ferr[k] = np.linalg.norm(d.site_xpos[fl] - plan.xyz[k])
        jerr[k] = np.abs(d.qpos[lq] - plan.theta[k]).max()
        gap[k] = np.linalg.norm(d.site_xpos[fl] - d.site_xpos[hp])
        if k == nstep:
            break
        pd = kp * (plan.theta[k] - d.qpos[lq]) + kd * (plan.dtheta[k] - d.qvel[lv])
        fb[k] = np.abs(pd).max()
        if record is not None:
            record.append(pd)
        d.ctrl[:] = ff[k] + pd
        mujoco.mj_step(m, d)
        if not np.all(np.isfinite(d.qpos)):
            raise FloatingPointError(f"closed-chain simulation diverged at t = {t[k]:.4f} s")
    extra = np.abs(plan.tau - plan.tau_lm).max()
    return ClosedChainCheck(t, ferr, jerr, gap, float(ferr.max()), fb, float(fb.max() / extra))


def _effective_inertia(m, d, lv, hv) -> np.ndarray:
    """LWR joint-space inertia with the HOBM reflected through the flange (6, 6) [kg*m^2]."""
    mm = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, mm)
    jf = np.zeros((3, m.nv))
    jp = np.zeros((3, m.nv))
    mujoco.mj_jacSite(m, d, jf, None, m.site(lwr.FLANGE_SITE).id)
    mujoco.mj_jacSite(m, d, jp, None, m.site(CHAIN_PREFIX + HOBM_SITE).id)
    jl = jf[:, lv]
    jh = jp[:, hv]
    jh_inv = np.linalg.inv(jh)
    lam = jh_inv.T @ mm[np.ix_(hv, hv)] @ jh_inv
    return mm[np.ix_(lv, lv)] + jl.T @ lam @ jl
