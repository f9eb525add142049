"""Coupled rigid HOBM + 6-DOF LWR: the robot's input torques with and without the HOBM (§4).

The paper's method (§4, Fig. 9), with MuJoCo doing every dynamics computation:

1. The LWR follows a joint trajectory ``theta(t)`` (the paper's: ``theta1`` from
   -40 deg to 40 deg with parabolic blends of ``tau = 0.2 s``, ``t_f = 2 s``;
   ``theta2..6 = -45, 90, -225, 90, 0 deg``). Its own torques
   ``tau_lm = M theta'' + V theta' + G`` come from ``mj_inverse`` on ``lwr6.xml``.
2. The payload point is the flange: ``x = p_flange(theta)``,
   ``x' = J_lm theta'``, ``x'' = J_lm theta'' + J_lm' theta'`` (``mj_jacSite``,
   ``mj_jacDot``; only the translational rows: the payload hangs on a ball joint).
3. The HOBM's joints ``phi = (phi1, phi2, s)`` follow from its inverse kinematics
   (:func:`sim_backend.kinematics.check_path`; ``s`` = the payload's height),
   ``phi' = J_H^-1 x'`` and ``phi'' = J_H^-1 (x'' - J_H' phi')``, with the HOBM's
   3x3 Jacobian from MuJoCo.
4. ``tau_H`` = ``mj_inverse`` on the gravity-balanced HOBM (its joints are passive;
   ``tau_H`` is what would have to drive them), and ``F_H = J_H^-T tau_H`` is the
   force the HOBM needs at the payload point, which the robot must supply.
5. The robot pushes the HOBM with ``F_H``, so the HOBM pushes the flange with
   ``-F_H``; the robot's joints must add ``J_lm^T F_H``:
   ``tau = tau_lm + J_lm^T F_H`` (the paper prints ``J_lm F_H``; the transpose is
   needed for the dimensions and by virtual work: ``tau . theta' = tau_lm . theta'
   + F_H . x'``).

The payload is a point mass on the HOBM side (bottom of link 3, balanced with
link 3); no moment passes between flange and payload.

:class:`CoupledBackend` (study model ``coupled_lwr``) runs DOEs on this model;
:func:`simulate_closed_chain` forward-simulates LWR + HOBM joined by an equality
constraint with the computed torques, as an independent cross-check.
Units: SI throughout (m, rad, s, kg, N, N*m).
"""

from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import mujoco
import numpy as np

from sim_backend.errors import ParameterError, TrajectoryError
from sim_backend import kinematics, lwr, peaks
from sim_backend.backend import Parameter, RunOutcome, resolve_parameters
from sim_backend.model import AnalysisDefaults, Model, Prepared, ReportSection, failed_outcome

VERSION = "2"
HOBM_XML = Path(__file__).resolve().parent / "models" / "telescopic_hobm" / "telescopic_hobm.xml"
HOBM_JOINTS = ("hobm_phi1", "hobm_phi2", "hobm_s")
HOBM_SITE = "hobm_payload_point"
#: Table 1 (HOBM): link lengths [m]
HOBM_L1, HOBM_L2, HOBM_L3 = 1.4, 1.5, 0.6
_HOBM_LINKS = ("hobm_link1", "hobm_link2", "hobm_link3")
#: prefix of the HOBM's element names inside the closed-chain model
CHAIN_PREFIX = "chain/"

_DEG = math.pi / 180.0
#: bytes the trajectory holds per sample: joint angles, rates, accelerations, Jacobians,
#: HOBM joints, forces and both torque sets (a generous bound, for refusing impossible runs)
BYTES_PER_SAMPLE = 128 * 8


def _p(name, default, unit, doc, low=-math.inf, high=math.inf, low_open=False, kind="scalar",
       section="model", choices=None) -> Parameter:
    return Parameter(name, default, unit, doc, low, high, low_open, choices, kind, section)


PARAMETERS: dict[str, Parameter] = {
    p.name: p
    for p in [
        _p("payload_mass", 20.0, "kg", "payload, a point mass at the bottom of HOBM link 3 (balanced)", 0.0, 1000.0),
        _p("hobm_mass_scale", 1.0, "-", "factor on the masses and inertias of HOBM links 1-3 (Table 1 = 1)",
           0.0, 100.0, low_open=True),
        _p("hobm_base", [-2.2, -0.2], "m", "HOBM column axis (x, y); default keeps |sin phi2| > 0.7 on the path",
           kind="vector2"),
        _p("hobm_base_dx", 0.0, "m", "offset of the HOBM column along x from hobm_base (a DOE factor)"),
        _p("hobm_base_dy", 0.0, "m", "offset of the HOBM column along y from hobm_base (a DOE factor)"),
        _p("hobm_height", 0.6, "m", "height of the plane of HOBM links 1-2; link 3 reaches from it to 0.6 m below",
           0.0, 5.0, low_open=True),
        _p("hobm_elbow", "right", "-", "HOBM elbow side (sign of phi2)", kind="text", choices=("left", "right")),
        _p("min_margin", 0.1, "-", "smallest allowed HOBM singularity margin |sin phi2| on the path", 0.0, 1.0),
        _p("t_final", 2.0, "s", "motion time t_f (paper: 2 s)", 0.0, 60.0, low_open=True, section="trajectory"),
        _p("tau_blend", 0.2, "s", "blend time tau of theta1's parabolic start and stop (paper: 0.2 s)", 0.0, 30.0,
           low_open=True, section="trajectory"),
        _p("theta1_start", -40.0 * _DEG, "rad", "theta1 at t = 0 (paper: -40 deg)", section="trajectory"),
        _p("theta1_end", 40.0 * _DEG, "rad", "theta1 at t = t_f (paper: 40 deg)", section="trajectory"),
        _p("theta2", -45.0 * _DEG, "rad", "fixed theta2 (paper: -45 deg)", section="trajectory"),
        _p("theta3", 90.0 * _DEG, "rad", "fixed theta3 (paper: 90 deg)", section="trajectory"),
        _p("theta4", -225.0 * _DEG, "rad", "fixed theta4 (paper: -225 deg)", section="trajectory"),
        _p("theta5", 90.0 * _DEG, "rad", "fixed theta5 (paper: 90 deg)", section="trajectory"),
        _p("theta6", 0.0, "rad", "fixed theta6 (paper: 0 deg)", section="trajectory"),
        _p("sample_dt", 0.005, "s", "time step of the sampled trajectory", 0.0, 0.1, low_open=True,
           section="trajectory"),
    ]
}

RESPONSES: dict[str, str] = {
    **{f"peak_tau{i}": "N*m" for i in range(1, 7)},
    **{f"peak_tau{i}_hobm": "N*m" for i in range(1, 7)},
    "peak_tau_max_hobm": "N*m",
    "peak_force_hobm": "N",
    "min_hobm_margin": "-",
}


# ---------------------------------------------------------------------------- parameters
def resolve(values: Mapping[str, Any], source: str = "parameters") -> dict[str, Any]:
    """Check parameter values and fill in defaults.

    Raises
    ------
    ParameterError
        For an unknown name, a value outside its domain or ``t_final <= 2 tau_blend``.
    """
    out = resolve_parameters(PARAMETERS, values, "coupled_lwr", source)
    if out["t_final"] <= 2.0 * out["tau_blend"]:
        raise ParameterError(
            f"{source}: t_final = {out['t_final']:g} s must exceed 2 tau_blend = {2 * out['tau_blend']:g} s"
        )
    return out


def hobm_base(v: Mapping[str, Any]) -> tuple[float, float]:
    """The HOBM column axis (x, y) [m] for resolved parameters: ``hobm_base`` + offsets."""
    return (v["hobm_base"][0] + v["hobm_base_dx"], v["hobm_base"][1] + v["hobm_base_dy"])


def hobm_z_range(v: Mapping[str, Any]) -> tuple[float, float]:
    """Heights the payload point can take [m]: link 3 hangs 0 to 0.6 m below the arm."""
    return (v["hobm_height"] - HOBM_L3, v["hobm_height"])


# ---------------------------------------------------------------------------- trajectory
def theta1_profile(t, theta_i: float, theta_f: float, tau: float, t_f: float):
    """The paper's blended ramp (§4) and its derivatives.

    ``theta1 = theta_i + alpha t^2 / 2`` for ``t <= tau``, ``theta_i + (t - tau/2) omega``
    up to ``t_f - tau``, then ``theta_f - alpha (t_f - t)^2 / 2``, with
    ``omega = (theta_f - theta_i) / (t_f - tau)`` and ``alpha = omega / tau``.

    Parameters
    ----------
    t : array_like
        Times [s]; clipped to [0, t_f].

    Returns
    -------
    q, qd, qdd : ndarray
        Angle [rad], rate [rad/s], acceleration [rad/s^2] (the acceleration of the
        first branch at ``t = tau``, of the middle one at ``t = t_f - tau``).
    """
    t = np.clip(np.asarray(t, dtype=float), 0.0, t_f)
    omega = (theta_f - theta_i) / (t_f - tau)
    alpha = omega / tau
    start = t <= tau
    end = t > t_f - tau
    q = np.where(start, theta_i + 0.5 * alpha * t**2,
                 np.where(end, theta_f - 0.5 * alpha * (t_f - t) ** 2, theta_i + (t - 0.5 * tau) * omega))
    qd = np.where(start, alpha * t, np.where(end, alpha * (t_f - t), omega))
    qdd = np.where(start, alpha, np.where(end, -alpha, 0.0))
    return q, qd, qdd


def sample_times(v: Mapping[str, Any]) -> np.ndarray:
    """Sample times 0..t_f [s] at ``sample_dt`` (the last one exactly ``t_f``)."""
    n = max(2, int(math.ceil(v["t_final"] / v["sample_dt"] - 1e-9)) + 1)
    return np.linspace(0.0, v["t_final"], n)


def lwr_trajectory(v: Mapping[str, Any], t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """LWR joint positions, rates and accelerations, each of shape (n, 6) [rad, rad/s, rad/s^2]."""
    t = np.asarray(t, dtype=float)
    q1, qd1, qdd1 = theta1_profile(t, v["theta1_start"], v["theta1_end"], v["tau_blend"], v["t_final"])
    q = np.empty((t.size, 6))
    q[:, 0] = q1
    q[:, 1:] = [v[f"theta{i}"] for i in range(2, 7)]
    qd = np.zeros_like(q)
    qd[:, 0] = qd1
    qdd = np.zeros_like(q)
    qdd[:, 0] = qdd1
    return q, qd, qdd


# ---------------------------------------------------------------------------- models
def hobm_spec(v: Mapping[str, Any]) -> mujoco.MjSpec:
    """The telescopic HOBM of ``telescopic_hobm.xml`` with the point's placement and masses."""
    spec = mujoco.MjSpec.from_file(str(HOBM_XML))
    bx, by = hobm_base(v)
    spec.body("hobm_column").pos = [bx, by, 0.0]
    h = v["hobm_height"]
    spec.body("hobm_link1").pos = [0.0, 0.0, h]
    spec.body("hobm_link3").pos = [HOBM_L2, 0.0, -h]
    spec.joint("hobm_s").range = [h - HOBM_L3, h]
    spec.geom("hobm_column_visual").fromto = [0.0, 0.0, 0.0, 0.0, 0.0, h]
    k = v["hobm_mass_scale"]
    for name in _HOBM_LINKS:
        body = spec.body(name)
        body.mass = body.mass * k
        body.inertia = np.asarray(body.inertia) * k
    payload = spec.body("hobm_payload")
    payload.mass = v["payload_mass"]
    payload.inertia = [0.0, 0.0, 0.0]  # a point mass (the file's 1e-6 only keeps viewers happy)
    return spec


def _hobm_key(v: Mapping[str, Any]) -> str:
    keys = ("payload_mass", "hobm_mass_scale", "hobm_base", "hobm_base_dx", "hobm_base_dy", "hobm_height")
    return json.dumps({k: v[k] for k in keys}, sort_keys=True)


@functools.lru_cache(maxsize=64)
def _hobm_model_cached(key: str) -> mujoco.MjModel:
    return hobm_spec(json.loads(key)).compile()


def hobm_model(v: Mapping[str, Any]) -> mujoco.MjModel:
    """Compiled HOBM model for resolved parameters ``v`` (cached; do not edit it)."""
    return _hobm_model_cached(_hobm_key(v))


@functools.lru_cache(maxsize=1)
def _lwr_model() -> mujoco.MjModel:
    return lwr.load_lwr_model()


# ---------------------------------------------------------------------------- §4 method
@dataclass(frozen=True)
class CoupledResult:
    """Coupled inverse dynamics along a trajectory; arrays have n = len(t) rows.

    Attributes
    ----------
    t : ndarray (n,)
        Times [s].
    theta, dtheta, ddtheta : ndarray (n, 6)
        LWR joint motion [rad, rad/s, rad/s^2].
    xyz, dxyz, ddxyz : ndarray (n, 3)
        Flange = payload point position, velocity, acceleration in the world [m, m/s, m/s^2].
    phi, dphi, ddphi : ndarray (n, 3)
        HOBM joints (phi1 [rad], phi2 [rad], s [m]) and their derivatives.
    tau_lm : ndarray (n, 6)
        LWR torques without the HOBM [N*m].
    tau_hobm_joints : ndarray (n, 3)
        HOBM joint loads (N*m, N*m, N) that its motion needs.
    force_hobm : ndarray (n, 3)
        ``F_H = J_H^-T tau_H``: force the robot applies to the HOBM at the payload point [N].
    tau : ndarray (n, 6)
        LWR torques with the HOBM, ``tau_lm + J_lm^T F_H`` [N*m].
    margin : ndarray (n,)
        HOBM singularity margin ``|sin phi2|`` [-].
    """

    t: np.ndarray
    theta: np.ndarray
    dtheta: np.ndarray
    ddtheta: np.ndarray
    xyz: np.ndarray
    dxyz: np.ndarray
    ddxyz: np.ndarray
    phi: np.ndarray
    dphi: np.ndarray
    ddphi: np.ndarray
    tau_lm: np.ndarray
    tau_hobm_joints: np.ndarray
    force_hobm: np.ndarray
    tau: np.ndarray
    margin: np.ndarray


def _point_kinematics(m, d, site_id, q, qd, qdd):
    """Site position, Jacobian (3, nv), velocity and acceleration for one state."""
    d.qpos[:] = q
    d.qvel[:] = qd
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comPos(m, d)
    mujoco.mj_comVel(m, d)
    jac = np.zeros((3, m.nv))
    mujoco.mj_jacSite(m, d, jac, None, site_id)
    jdot = np.zeros((3, m.nv))
    point = d.site_xpos[site_id].copy()
    mujoco.mj_jacDot(m, d, jdot, None, point, m.site_bodyid[site_id])
    return point, jac, jac @ qd, jac @ qdd + jdot @ qd


def lwr_path(v: Mapping[str, Any], t=None):
    """Flange (payload) positions along the trajectory: ``(t, xyz)`` of shapes (n,), (n, 3) [s, m]."""
    t = sample_times(v) if t is None else np.asarray(t, dtype=float)
    q, _, _ = lwr_trajectory(v, t)
    m = _lwr_model()
    d = mujoco.MjData(m)
    sid = m.site(lwr.FLANGE_SITE).id
    xyz = np.empty((t.size, 3))
    for k in range(t.size):
        d.qpos[:] = q[k]
        mujoco.mj_kinematics(m, d)
        xyz[k] = d.site_xpos[sid]
    return t, xyz


def coupled_torques(params: Mapping[str, Any] | None = None, t=None) -> CoupledResult:
    """The §4 coupled inverse dynamics along the trajectory of ``params``.

    Parameters
    ----------
    params : mapping, optional
        Parameters of :data:`PARAMETERS` (defaults: the paper's case).
    t : array_like of shape (n,), optional
        Times [s]; default :func:`sample_times`.

    Raises
    ------
    ParameterError
        For bad parameters.
    TrajectoryError
        If the payload path leaves the HOBM's workspace, its height range, or
        comes nearer a HOBM singularity than ``min_margin``.
    """
    v = resolve(params or {})
    t = sample_times(v) if t is None else np.asarray(t, dtype=float)
    n = t.size
    q, qd, qdd = lwr_trajectory(v, t)

    ml = _lwr_model()
    dl = mujoco.MjData(ml)
    sid = ml.site(lwr.FLANGE_SITE).id
    xyz = np.empty((n, 3))
    dxyz = np.empty((n, 3))
    ddxyz = np.empty((n, 3))
    jl = np.empty((n, 3, 6))
    tau_lm = np.empty((n, 6))
    for k in range(n):
        xyz[k], jl[k], dxyz[k], ddxyz[k] = _point_kinematics(ml, dl, sid, q[k], qd[k], qdd[k])
        dl.qacc[:] = qdd[k]
        mujoco.mj_inverse(ml, dl)
        tau_lm[k] = dl.qfrc_inverse

    base = hobm_base(v)
    phi1, phi2 = kinematics.check_path(
        xyz, t, HOBM_L1, HOBM_L2, base, v["hobm_elbow"], v["min_margin"], what="payload path"
    )
    zmin, zmax = hobm_z_range(v)
    bad = np.flatnonzero((xyz[:, 2] < zmin - 1e-12) | (xyz[:, 2] > zmax + 1e-12))
    if bad.size:
        i = bad[0]
        raise TrajectoryError(
            f"payload path leaves the HOBM's height range at t = {t[i]:.3f} s: z = {xyz[i, 2]:.3f} m, "
            f"link 3 reaches {zmin:.3f} to {zmax:.3f} m (hobm_height = {v['hobm_height']:g} m)"
        )

    mh = hobm_model(v)
    dh = mujoco.MjData(mh)
    hid = mh.site(HOBM_SITE).id
    phi = np.column_stack([phi1, phi2, xyz[:, 2]])
    dphi = np.empty((n, 3))
    ddphi = np.empty((n, 3))
    tau_h = np.empty((n, 3))
    force = np.empty((n, 3))
    tau = np.empty((n, 6))
    for k in range(n):
        dh.qpos[:] = phi[k]
        mujoco.mj_kinematics(mh, dh)
        mujoco.mj_comPos(mh, dh)
        jh = np.zeros((3, 3))
        mujoco.mj_jacSite(mh, dh, jh, None, hid)
        dphi[k] = np.linalg.solve(jh, dxyz[k])
        _, jh, _, acc_bias = _point_kinematics(mh, dh, hid, phi[k], dphi[k], np.zeros(3))
        ddphi[k] = np.linalg.solve(jh, ddxyz[k] - acc_bias)
        dh.qacc[:] = ddphi[k]
        mujoco.mj_inverse(mh, dh)
        tau_h[k] = dh.qfrc_inverse
        force[k] = np.linalg.solve(jh.T, tau_h[k])
        tau[k] = tau_lm[k] + jl[k].T @ force[k]
    return CoupledResult(t, q, qd, qdd, xyz, dxyz, ddxyz, phi, dphi, ddphi, tau_lm, tau_h, force, tau,
                         kinematics.singularity_margin(phi2))


# ---------------------------------------------------------------------------- closed chain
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


# ---------------------------------------------------------------------------- backend
def torques_frame(result: CoupledResult):
    """``torques.csv``'s table: columns t [s], tau1..tau6, tau1_hobm..tau6_hobm [N*m]."""
    import pandas as pd

    cols = {"t": result.t}
    cols.update({f"tau{i + 1}": result.tau_lm[:, i] for i in range(6)})
    cols.update({f"tau{i + 1}_hobm": result.tau[:, i] for i in range(6)})
    return pd.DataFrame(cols)


#: how far beside a corner of the blended ramp its one-sided values are taken [s]
CORNER_OFFSET = 1e-9


def corner_result(v: Mapping[str, Any]) -> CoupledResult:
    """The run at both sides of each corner of the ramp, where the acceleration jumps.

    The torques jump with the acceleration and often peak right at a corner, which
    the sample grid misses by up to a sample's worth of their slope; these four
    points give the peak read-out the values at the corners themselves.
    """
    tau, tf = v["tau_blend"], v["t_final"]
    t = [tau - CORNER_OFFSET, tau + CORNER_OFFSET, tf - tau - CORNER_OFFSET, tf - tau + CORNER_OFFSET]
    return coupled_torques(v, t=np.clip(t, 0.0, tf))


def responses_of(result: CoupledResult, corners: CoupledResult | None = None) -> dict[str, float]:
    """Peak responses of one run (see :data:`RESPONSES`).

    With ``corners`` (:func:`corner_result` of the same parameters) each peak is read
    from the smooth pieces between the ramp's corners (:func:`sim_backend.peaks.phase_peaks`):
    the corner values themselves, and a peak between samples located by a parabola, so
    the peaks move smoothly with the motion time instead of with where the samples fall.
    """
    if corners is None:
        t, order, bounds, pieces = result.t, slice(None), [], [0]
    else:
        # samples much nearer a corner than their spacing are left out: the corner's own
        # values stand there, and nodes a nanosecond apart would make the parabolas ill-posed
        gap = 0.25 * float(np.diff(result.t).min()) if result.t.size > 1 else 0.0
        near = np.abs(result.t[:, None] - corners.t[None, :]).min(axis=1) < gap
        keep = np.concatenate([np.flatnonzero(~near), result.t.size + np.arange(corners.t.size)])
        t = np.concatenate([result.t, corners.t])[keep]
        order = keep[np.argsort(t, kind="stable")]
        t = np.concatenate([result.t, corners.t])[order]
        bounds = [float(corners.t[0] + CORNER_OFFSET), float(corners.t[2] + CORNER_OFFSET)]
        pieces = [0, 0, 0]

    def peak(name: str, i: slice) -> float:
        series = getattr(result, name)[:, i]
        if corners is not None:
            series = np.concatenate([series, getattr(corners, name)[:, i]])[order]
        return float(peaks.phase_peaks(t, series, bounds, pieces)[0])

    out = {f"peak_tau{i + 1}": peak("tau_lm", slice(i, i + 1)) for i in range(6)}
    out.update({f"peak_tau{i + 1}_hobm": peak("tau", slice(i, i + 1)) for i in range(6)})
    out["peak_tau_max_hobm"] = max(out[f"peak_tau{i}_hobm"] for i in range(1, 7))
    out["peak_force_hobm"] = peak("force_hobm", slice(None))
    out["min_hobm_margin"] = float(result.margin.min())
    return out


def trace_frame(result: CoupledResult):
    """A run's time history (``doe simulate --trace``, ``traces/``), one row per sample.

    Columns: ``t`` [s]; ``theta1``..``theta6`` [rad] (LWR joints); ``tau1``..``tau6``
    [N*m] (LWR torques without the HOBM, ``tau_lm``); ``tau1_hobm``..``tau6_hobm``
    [N*m] (with it, ``tau``); ``force_hobm_x/y/z`` [N] (``F_H``, the force the robot
    applies to the HOBM at the payload point); ``hobm_margin`` [-] (``|sin phi2|``).
    """
    frame = torques_frame(result)
    for i in range(6):
        frame[f"theta{i + 1}"] = result.theta[:, i]
    for k, axis in enumerate("xyz"):
        frame[f"force_hobm_{axis}"] = result.force_hobm[:, k]
    frame["hobm_margin"] = result.margin
    order = ["t", *(f"theta{i}" for i in range(1, 7)), *(c for c in frame.columns if c.startswith("tau")),
             "force_hobm_x", "force_hobm_y", "force_hobm_z", "hobm_margin"]
    return frame[order]


class CoupledBackend(Model):
    """The coupled rigid HOBM + LWR as a DOE model (study model ``coupled_lwr``).

    A run is the §4 inverse dynamics along the trajectory (a few hundred
    ``mj_inverse`` calls, about 20 ms). Responses [N*m]: ``peak_tau{i}`` = max |tau_i|
    without the HOBM, ``peak_tau{i}_hobm`` with it, ``peak_tau_max_hobm`` the
    largest of those; ``peak_force_hobm`` [N] the largest |F_H|; ``min_hobm_margin``
    [-] the smallest |sin phi2|. A point whose path leaves the HOBM's workspace or
    nears its singularity fails with the reason. Its trace is :func:`trace_frame`;
    its MJCF export is the closed chain (:func:`closed_chain_spec`) with keyframe
    ``start`` on the trajectory.
    """

    name = "coupled_lwr"
    readmes = ("models/lwr6/README.md", "models/telescopic_hobm/README.md")
    version = VERSION
    parameters = PARAMETERS
    responses = RESPONSES
    labels = {
        **{f"peak_tau{i}": f"peak LWR torque τ{i} without the HOBM" for i in range(1, 7)},
        **{f"peak_tau{i}_hobm": f"peak LWR torque τ{i} with the HOBM" for i in range(1, 7)},
        "peak_tau_max_hobm": "peak LWR joint torque with the HOBM",
        "peak_force_hobm": "peak HOBM force on the LWR",
        "min_hobm_margin": "smallest HOBM margin |sin φ2|",
        "t_final": "motion time", "hobm_base_dx": "HOBM column offset", "payload_mass": "payload mass",
    }
    sources = (lwr.LWR_XML, HOBM_XML)
    capabilities = frozenset({"simulate", "trace", "export_mjcf", "task", "nominal_outputs"})
    #: the shortest motion time keeping every LWR joint torque at or below
    #: 150 N*m with the HOBM (torques fall as the move slows: side "lower"),
    #: the HOBM column offset tuned
    analysis_defaults = AnalysisDefaults(target=150.0, solve="t_final", side="lower",
                                         tune="hobm_base_dx", response="peak_tau_max_hobm")
    #: the largest joint torque is exactly the largest of the joints' peaks (responses_of):
    #: each joint's peak is smooth where the largest has a ridge (two joints trading places)
    maxima = {"peak_tau_max_hobm": tuple(f"peak_tau{i}_hobm" for i in range(1, 7))}
    #: the paper's Fig. 9 from torques.csv
    report_sections = (ReportSection("coupled_torques"),)

    # ------------------------------------------------------------------ hooks
    def _engine_version(self) -> str:
        return mujoco.__version__

    def _resolve(self, values: Mapping[str, Any], source: str) -> dict[str, Any]:
        return resolve(values, source)

    def _run_bytes(self, v: Mapping[str, Any]) -> tuple[float, str, str]:
        samples = v["t_final"] / v["sample_dt"] + 1.0
        why = f"{samples:.3g} samples of {v['sample_dt']:g} s over {v['t_final']:g} s"
        return samples * BYTES_PER_SAMPLE, "sample_dt", why

    def _check(self, resolved: Mapping[str, Any]) -> None:
        coupled_torques(resolved)  # the nominal path must be feasible

    def _task(self, v: Mapping[str, Any]) -> dict:
        t, xyz = lwr_path(v)
        return {
            "hobm": {
                "base": hobm_base(v),
                "l1": HOBM_L1,
                "l2": HOBM_L2,
                "elbow": v["hobm_elbow"],
                "z_range": hobm_z_range(v),
            },
            "lwr": {"base": (0.0, 0.0, 0.0), "yaw": 0.0},
            "path": {"t": t, "xyz": xyz},
        }

    def _mjcf(self, v: Mapping[str, Any]) -> str:
        return closed_chain_mjcf(v)

    def _nominal_outputs(self, v: Mapping[str, Any], folder: Path) -> list[Path]:
        """``torques.csv`` (at the fixed parameters) and ``lwr.xml``."""
        csv = folder / "torques.csv"
        torques_frame(coupled_torques(v)).to_csv(csv, index=False, float_format="%.10g")
        xml = folder / "lwr.xml"
        xml.write_text(lwr.LWR_XML.read_text())
        return [csv, xml]

    # ------------------------------------------------------------------ runs
    def run_batch(
        self,
        prepared: Prepared,
        points: Sequence[Mapping[str, float]],
        nthread: int = 1,
        traces: bool = False,
    ) -> list[RunOutcome]:
        """Evaluate each point (overrides of the fixed parameters); outcomes in order.

        A point costs about 20 ms of mostly Python-level work (one mj_inverse
        per sample), so large batches are split over ``nthread`` joblib worker
        processes, where threads would share one interpreter lock; small ones
        stay in-process (a worker costs more to start than they take). Each
        point's numbers are the same either way. With ``traces`` each outcome
        carries the :func:`trace_frame` table.
        """
        nproc = max(1, int(nthread))
        if nproc > 1 and len(points) >= PARALLEL_MIN_POINTS:
            from joblib import Parallel, delayed

            index = list(range(len(points)))
            done = Parallel(n_jobs=nproc, backend="loky")(
                delayed(_evaluate)(prepared, points[i::nproc], traces, index[i::nproc]) for i in range(nproc)
            )
            outcomes: list[RunOutcome] = [None] * len(points)  # type: ignore[list-item]
            for i, part in enumerate(done):
                outcomes[i::nproc] = part
            return outcomes
        return _evaluate(prepared, points, traces)


#: batches at least this large are spread over worker processes: a round of the limit check's
#: root-finding (one run per check point) is this large, and the workers persist between rounds
PARALLEL_MIN_POINTS = 8


def _evaluate(prepared: Prepared, points: Sequence[Mapping[str, float]], traces: bool,
              index: Sequence[int] | None = None) -> list[RunOutcome]:
    """The points one after another, in this process (see CoupledBackend.run_batch).

    ``index`` numbers the points in the caller's batch, for the messages.
    """
    outcomes = []
    for i, point in zip(index if index is not None else range(len(points)), points):
        try:
            v = resolve({**prepared.fixed, **point}, f"run {i}")
            result = coupled_torques(v)
            corners = corner_result(v)
        except (ParameterError, TrajectoryError) as exc:
            outcomes.append(failed_outcome(RESPONSES, str(exc)))
            continue
        extra = {"trace": trace_frame(result)} if traces else {}
        outcomes.append(RunOutcome("done", responses_of(result, corners), "", int(result.t.size), extra))
    return outcomes
