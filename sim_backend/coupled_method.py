"""The paper's method (§4, Fig. 9): the LWR's input torques with and without the rigid HOBM.

MuJoCo does every dynamics computation:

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
link 3); no moment passes between flange and payload. Here too: the parameters,
the trajectory and the two MuJoCo models the method runs on. Steps 1-4 need MuJoCo's
quantities at every sample; :mod:`sim_backend.coupled_dynamics` gets them from a few
MuJoCo calls per model (both arms' dynamics have a closed structure along this
trajectory, checked against MuJoCo's own per-sample calls before use), and falls back
to those calls, one sample at a time, for a model the structure does not fit.
Units: SI throughout (m, rad, s, kg, N, N*m).
"""

from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import mujoco
import numpy as np

from sim_backend import coupled_dynamics, kinematics, lwr
from sim_backend.backend import Parameter, resolve_parameters
from sim_backend.errors import ParameterError, TrajectoryError

HOBM_XML = Path(__file__).resolve().parent / "models" / "telescopic_hobm" / "telescopic_hobm.xml"


HOBM_JOINTS = ("hobm_phi1", "hobm_phi2", "hobm_s")


HOBM_SITE = "hobm_payload_point"


#: Table 1 (HOBM): link lengths [m]
HOBM_L1, HOBM_L2, HOBM_L3 = 1.4, 1.5, 0.6


_HOBM_LINKS = ("hobm_link1", "hobm_link2", "hobm_link3")


_DEG = math.pi / 180.0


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


@functools.lru_cache(maxsize=64)
def _lwr_sweep(pose: tuple[float, ...]) -> coupled_dynamics.LwrSweep | None:
    """The LWR turning joint 1 in the pose ``(theta2..6)`` (None: evaluate per sample)."""
    ml = _lwr_model()
    return coupled_dynamics.lwr_sweep(ml, ml.site(lwr.FLANGE_SITE).id, (0.0, *pose))


@functools.lru_cache(maxsize=64)
def _hobm_structure(key: str) -> tuple[bool, coupled_dynamics.HobmDynamics | None]:
    """For the HOBM of ``key``: whether its closed-form Jacobians hold, and its identified dynamics."""
    mh = _hobm_model_cached(key)
    lo, hi = mh.jnt_range[mh.joint("hobm_s").id]
    s_mid = 0.5 * (lo + hi)
    closed = coupled_dynamics.hobm_kinematics_hold(mh, mh.site(HOBM_SITE).id, HOBM_L1, HOBM_L2, s_mid)
    return closed, coupled_dynamics.hobm_dynamics(mh, s_mid)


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

    # The per-sample MuJoCo work in closed structure where the models have it
    # (sim_backend.coupled_dynamics: identified from MuJoCo and probed against it once per
    # model); otherwise MuJoCo's calls one sample at a time
    ml = _lwr_model()
    sid = ml.site(lwr.FLANGE_SITE).id
    # (a path that reaches joint 1's limit, where a limit force would act, goes sample by sample)
    pad = float(ml.jnt_margin[0])  # a limit acts from its margin on
    lo, hi = (ml.jnt_range[0][0] + pad, ml.jnt_range[0][1] - pad) if ml.jnt_limited[0] else (-np.inf, np.inf)
    sweep = (_lwr_sweep(tuple(q[0, 1:])) if n and not (qd[:, 1:].any() or qdd[:, 1:].any())
             and lo < q[:, 0].min() and q[:, 0].max() < hi else None)
    if sweep is not None:
        xyz, jl, dxyz, ddxyz, tau_lm = sweep.evaluate(q[:, 0], qd[:, 0], qdd[:, 0])
    else:
        xyz, jl, dxyz, ddxyz, tau_lm = coupled_dynamics.lwr_states(ml, sid, q, qd, qdd)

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

    key = _hobm_key(v)
    mh = _hobm_model_cached(key)
    hid = mh.site(HOBM_SITE).id
    closed, dyn = _hobm_structure(key)
    phi = np.column_stack([phi1, phi2, xyz[:, 2]])
    # the HOBM's joint rates, then its acceleration bias J' phi', then its joint loads
    if closed:
        jh = coupled_dynamics.hobm_jacobian(phi, HOBM_L1, HOBM_L2)
    else:
        jh, _ = coupled_dynamics.hobm_jacobians_mujoco(mh, hid, phi, np.zeros_like(phi))
    dphi = np.linalg.solve(jh, dxyz[..., None])[..., 0]
    if closed:
        bias = coupled_dynamics.hobm_bias(phi, dphi, HOBM_L1, HOBM_L2)
    else:
        _, bias = coupled_dynamics.hobm_jacobians_mujoco(mh, hid, phi, dphi)
    ddphi = np.linalg.solve(jh, (ddxyz - bias)[..., None])[..., 0]
    tau_h = dyn.loads(phi, dphi, ddphi) if dyn is not None else coupled_dynamics.hobm_states(mh, phi, dphi, ddphi)
    force = np.linalg.solve(np.swapaxes(jh, 1, 2), tau_h[..., None])[..., 0]
    tau = tau_lm + coupled_dynamics.matvec(np.swapaxes(jl, 1, 2), force)
    return CoupledResult(t, q, qd, qdd, xyz, dxyz, ddxyz, phi, dphi, ddphi, tau_lm, tau_h, force, tau,
                         kinematics.singularity_margin(phi2))
