"""cable_lift_lwr's method: the LWR's joint path along the cable lift's path and its joint torques there.

The cable-lift model (:mod:`sim_backend.cable_lift`) moves the payload along a
straight trapezoidal path and simulates the HOBM's links swinging on the cable;
it gives ``F(t)``, the force the robot exerts on the payload. This model puts the
LWR of :mod:`sim_backend.lwr` (a UR10's kinematics) at ``lwr_base`` (yaw
``lwr_yaw``) and makes it carry the payload at its flange along that path:

1. **Joint path.** Inverse kinematics (:class:`~sim_backend.workspace.LwrKinematics`)
   at knots every :data:`KNOT_STEP` of arc length ``s``, each solve seeded from the
   previous one (one branch, no jumps), with the workspace analysis's convention
   for the flange orientation: the orientation of the start configuration,
   turned about the vertical with the payload's azimuth seen from the base. At
   each knot the path derivatives follow exactly from the 6x6 flange Jacobian:
   ``theta' = J^-1 [d; psi' z]`` and ``theta'' = J^-1 ([0; psi'' z] - Jdot(theta') theta')``
   (``mj_jacDot``), with ``d`` the path direction and ``psi(s)`` the azimuth.
   The path is refused in one line (:class:`TrajectoryError`) where no solution
   continues it, where the flange Jacobian's inverse condition number falls below
   ``lwr_singularity_margin`` (an LWR singularity) or where the HOBM nears its own
   (:func:`sim_backend.cable_lift.check_path`, ``min_margin``).
2. **The LWR alone.** Along a fixed geometric path the rigid-body dynamics split
   into ``tau_lm = a(s) s'' + b(s) s'^2 + (g / 9.81) c(s)`` with
   ``a = M theta'``, ``b = M theta'' + C(theta, theta') theta'`` and ``c`` the
   gravity torques at 9.81 m/s^2: each is ``mj_inverse`` on ``lwr6.xml`` at the
   knot (exact, since the velocity terms are quadratic in the joint rates). A run
   evaluates cubic splines of these knot values at its own ``s(t)``, so the
   geometry is solved once per path and every run of a study shares it.
3. **Joint torques.** ``tau = tau_lm + J_p^T F`` with ``J_p`` the flange's
   translational Jacobian in the world frame.

Signs. ``F`` is the force the robot exerts on the payload (cable-lift's
``F = m (a - g) - T``: it carries the payload's inertia and weight and balances
the cable's pull ``T``). The payload pushes the flange with ``-F``, so the
robot's equation ``M theta'' + C theta' + G = tau + J_p^T (-F)`` gives
``tau = tau_lm + J_p^T F``. The payload is held at the flange point by a ball
joint: only forces pass (a point mass, as in the cable-lift model).

Units: SI throughout (m, rad, s, kg, N, N*m); rated speeds in rad/s. The study model
is :mod:`sim_backend.cable_lift_lwr`; the forward simulation that checks the rigid,
perfectly tracking robot assumed here is :mod:`sim_backend.cable_lift_lwr_check`.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any, Mapping

import mujoco
import numpy as np

from sim_backend import cable_lift, lwr
from sim_backend.backend import Parameter
from sim_backend.errors import ParameterError, TrajectoryError

#: bump when the computation or the response definitions change (part of every run's key)
VERSION = "1"
#: arc-length spacing of the inverse-kinematics knots [m]; cubic splines between
#: them keep the torques within ~2e-10 relative of Pinocchio's on the shipped path (tests/lwr_cable)
KNOT_STEP = 1e-3
#: position tolerance of each knot's inverse kinematics [m]
IK_TOL = 1e-11
#: largest correction of the predicted joints at a knot [rad]: more is a change of branch
#: (the predictor's own error is at most 2.4e-5 rad on the shipped path)
MAX_KNOT_JUMP = 0.05
#: the phases of a cycle, in the coded order of response ``limiting_phase`` (1, 2, 3)
PHASES = ("accelerating", "braking", "after_stop")
#: UR10 (CB3) joint torque ratings [N*m]: base, shoulder, elbow, wrists 1-3
UR10_TORQUE = (330.0, 330.0, 150.0, 56.0, 56.0, 56.0)
#: UR10 (CB3) joint speed ratings [rad/s] (120 deg/s base and shoulder, 180 deg/s elbow and wrists)
UR10_SPEED = tuple(math.radians(w) for w in (120.0, 120.0, 180.0, 180.0, 180.0, 180.0))
#: the cable-lift model's parameters this model takes as they are
_CABLE = tuple(cable_lift.PARAMETERS)

_OWN = [
    Parameter("rated_torque", list(UR10_TORQUE), "N*m",
              "rated (maximum) torque of joints 1-6: a UR10 CB3's 330, 330, 150, 56, 56, 56 N*m (user manual; "
              "ros-industrial universal_robot ur_description joint limits)", kind="vector6"),
    Parameter("rated_speed", list(UR10_SPEED), "rad/s",
              "rated (maximum) speed of joints 1-6: a UR10 CB3's 120, 120, 180, 180, 180, 180 deg/s "
              "(same sources)", kind="vector6"),
    Parameter("proxy_force", 120.0, "N",
              "the paper's stand-in for what the robot can take (sec. 4, Fig. 11): response proxy_utilisation "
              "is peak_effort / proxy_force", low=0.0, low_open=True),
    Parameter("lwr_singularity_margin", 0.02, "-",
              "smallest inverse condition number of the LWR's flange Jacobian the path may reach "
              "(LWR singularity margin, as the workspace analysis)", low=0.0, high=1.0),
]
PARAMETERS: dict[str, Parameter] = {**cable_lift.PARAMETERS, **{p.name: p for p in _OWN}}

JOINT_RESPONSES = {
    **{f"peak_tau{i}": "N*m" for i in range(1, 7)},
    **{f"torque_utilisation{i}": "-" for i in range(1, 7)},
    **{f"speed_utilisation{i}": "-" for i in range(1, 7)},
}
#: per-joint, per-phase torque utilisations: peak_torque_utilisation is their maximum
COMPONENTS = tuple(f"torque_utilisation{i}_{p}" for i in range(1, 7) for p in PHASES)
RESPONSES: dict[str, str] = {
    "peak_torque_utilisation": "-",
    **{c: "-" for c in COMPONENTS},
    "limiting_joint": "-",
    "limiting_phase": "-",
    "peak_speed_utilisation": "-",
    "proxy_utilisation": "-",
    **JOINT_RESPONSES,
    **cable_lift.RESPONSES,
}


def resolve(values: Mapping[str, Any], source: str = "parameters") -> dict[str, Any]:
    """Check parameter values and fill in defaults (the cable lift's, then the ratings).

    Raises
    ------
    ParameterError
        For an unknown name, a value outside its domain, or a rating that is not
        a positive finite number, quoting the value.
    """
    unknown = [k for k in values if k not in PARAMETERS]
    if unknown:
        raise ParameterError(f"{source}: unknown parameter {unknown[0]!r} of model 'cable_lift_lwr'; "
                             f"allowed: {', '.join(sorted(PARAMETERS))}")
    out = cable_lift.resolve({k: v for k, v in values.items() if k in _CABLE}, source)
    for p in _OWN:
        out[p.name] = p.check(values[p.name], source) if p.name in values else p.default
    for key in ("rated_torque", "rated_speed"):
        rating = out[key]
        if not all(math.isfinite(x) and x > 0 for x in rating):
            detail = (f"{key} = {rating!r} is not allowed; expected 6 positive numbers "
                      f"[{PARAMETERS[key].unit}], joints 1-6")
            raise ParameterError(f"{source}: {detail}", key=key, detail=detail)
    return out


# ---------------------------------------------------------------------------- joint path
@dataclass(frozen=True, eq=False)
class JointPath:
    """The LWR along the payload's path, at knots of arc length (one per :data:`KNOT_STEP`).

    Attributes
    ----------
    s : ndarray (n,)
        Arc length of the knots [m], 0 to the path length.
    theta, dtheta, ddtheta : ndarray (n, 6)
        Joint angles [rad] and their first and second derivatives with respect to
        ``s`` [rad/m, rad/m^2].
    a, b, c : ndarray (n, 6)
        Path dynamics [N*m per (m/s^2), per (m/s)^2, at 9.81 m/s^2]: ``tau_lm = a s'' + b s'^2 + (g/9.81) c``.
    jp : ndarray (n, 3, 6)
        Flange translational Jacobian in the world frame [m/rad].
    margin : ndarray (n,)
        Inverse condition number of the flange Jacobian ``[J_p / L; J_r]`` [-].
    xyz : ndarray (n, 3)
        The knots' positions in the world frame [m].
    """

    s: np.ndarray
    theta: np.ndarray
    dtheta: np.ndarray
    ddtheta: np.ndarray
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    jp: np.ndarray
    margin: np.ndarray
    xyz: np.ndarray

    @functools.cached_property
    def spline(self):
        """One cubic spline in ``s`` of every knot quantity (54 columns, see :meth:`at`)."""
        from scipy.interpolate import CubicSpline

        y = np.hstack([self.theta, self.dtheta, self.ddtheta, self.a, self.b, self.c,
                       self.jp.reshape(-1, 18)])
        return CubicSpline(self.s, y, axis=0)

    def at(self, s) -> dict[str, np.ndarray]:
        """Every knot quantity at arc lengths ``s`` (m,) [m], by name (``jp`` of shape (m, 3, 6)).

        ``s`` must not decrease (a run's samples): the samples at the path's end (the
        dwell) all take the last knot's values, so only the moving part is interpolated.
        """
        s = np.clip(np.asarray(s, dtype=float), self.s[0], self.s[-1])
        moving = int(np.searchsorted(s, self.s[-1], side="left"))
        y = np.empty((s.size, self.spline.c.shape[-1]))
        y[:moving] = self.spline(s[:moving])
        y[moving:] = self._end
        names = ("theta", "dtheta", "ddtheta", "a", "b", "c")
        out = {k: y[:, 6 * i: 6 * i + 6] for i, k in enumerate(names)}
        out["jp"] = y[:, 36:].reshape(-1, 3, 6)
        return out

    @functools.cached_property
    def _end(self) -> np.ndarray:
        return np.concatenate([self.theta[-1], self.dtheta[-1], self.ddtheta[-1], self.a[-1], self.b[-1],
                               self.c[-1], self.jp[-1].reshape(-1)])


def _rz(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def joint_path(v: Mapping[str, Any]) -> JointPath:
    """The LWR's joint path for resolved parameters ``v`` (cached per path geometry).

    Raises
    ------
    TrajectoryError
        One line naming the arc length ``s`` [m] and the position [m] (the path's
        geometry does not depend on the speed profile, so no time is named) and the
        reason: a start point out of reach, no continuing joint solution (the path
        leaves the LWR's reach), or the Jacobian's inverse condition number below
        ``lwr_singularity_margin``.
    """
    key = (tuple(v["start"]), tuple(v["end"]), tuple(v["lwr_base"]), float(v["lwr_yaw"]),
           float(v["lwr_singularity_margin"]))
    return _joint_path(key)


@functools.lru_cache(maxsize=16)
def _joint_path(key) -> JointPath:
    from sim_backend.workspace import LwrKinematics

    start, end, base, yaw, min_margin = key
    start, end, base = (np.asarray(x, dtype=float) for x in (start, end, base))
    length = float(np.linalg.norm(end - start))
    if not (math.isfinite(length) and 0.0 < length < 1e3):
        raise TrajectoryError(f"trajectory: the path from {start.tolist()} to {end.tolist()} m is not a "
                              "finite, non-zero length")
    n = max(2, int(math.ceil(length / KNOT_STEP)) + 1)
    s = np.linspace(0.0, length, n)
    direction = (end - start) / length
    xyz = start + s[:, None] * direction
    ryaw = _rz(yaw)
    pb = (xyz - base) @ ryaw  # world -> base frame (rows: ryaw^T p)
    db = ryaw.T @ direction
    # the payload's azimuth about the base's axis and its s-derivatives (a straight line:
    # u = x dy - y dx is constant, psi' = u / r^2, psi'' = -2 u (x dx + y dy) / r^4)
    r2 = pb[:, 0] ** 2 + pb[:, 1] ** 2
    u = pb[:, 0] * db[1] - pb[:, 1] * db[0]
    dpsi = u / r2
    ddpsi = -2.0 * u * (pb[:, 0] * db[0] + pb[:, 1] * db[1]) / r2**2
    psi = np.unwrap(np.arctan2(pb[:, 1], pb[:, 0]))

    kin = LwrKinematics(_lwr_model())
    m, d = kin.model, kin.data
    site = kin.site
    body = int(m.site_bodyid[site])
    q, ok = kin.start_configuration(pb[0])
    if not ok:
        raise TrajectoryError(f"trajectory: the payload's start point {_fmt(xyz[0])} m is out of the LWR's "
                              f"reach from lwr_base = {_fmt(base)} m; move the path or the LWR base")
    r_start = kin.pose(q)[1]
    theta = np.empty((n, 6))
    dtheta = np.empty((n, 6))
    ddtheta = np.empty((n, 6))
    margin = np.empty(n)
    jp = np.empty((n, 3, 6))
    jpd = np.zeros((3, m.nv))
    jrd = np.zeros((3, m.nv))
    z = np.array([0.0, 0.0, 1.0])
    for k in range(n):
        if k:
            q = q + dtheta[k - 1] * (s[k] - s[k - 1])  # predictor: the solve stays on the branch
        guess = q
        q, err, ok = kin.solve(q, pb[k], _rz(psi[k] - psi[0]) @ r_start, tol=IK_TOL)
        jump = float(np.abs(q - guess).max())
        if ok and jump > MAX_KNOT_JUMP:
            raise TrajectoryError(
                f"trajectory: the LWR's joint solution jumps by {jump:.3f} rad between knots at s = {s[k]:.3f} m "
                f"of {length:.3f} m, position {_fmt(xyz[k])} m: a change of branch near a singularity; move the "
                "path or the LWR base")
        if not ok:
            raise TrajectoryError(
                f"trajectory: the payload path leaves the LWR's reach at s = {s[k]:.3f} m of {length:.3f} m, "
                f"position {_fmt(xyz[k])} m: no joint solution continues from the previous point with the "
                f"flange orientation held (remaining error {err:.3g} m); move the path or the LWR base")
        j6 = kin.jacobian(q)
        js = j6.copy()
        js[:3] /= kin.length
        sv = np.linalg.svd(js, compute_uv=False)
        margin[k] = sv[-1] / sv[0]
        if margin[k] < min_margin:
            raise TrajectoryError(
                f"trajectory: the payload path comes near an LWR singularity at s = {s[k]:.3f} m of "
                f"{length:.3f} m, position {_fmt(xyz[k])} m: inverse condition number of the flange Jacobian "
                f"{margin[k]:.3f} < lwr_singularity_margin = {min_margin:g}; move the path or the LWR base")
        theta[k] = q
        dtheta[k] = np.linalg.solve(j6, np.concatenate([db, dpsi[k] * z]))
        d.qvel[kin.dadr] = dtheta[k]
        mujoco.mj_comVel(m, d)  # kin.jacobian ran mj_kinematics and mj_comPos at q
        mujoco.mj_jacDot(m, d, jpd, jrd, d.site_xpos[site], body)
        bias = np.concatenate([jpd[:, kin.dadr] @ dtheta[k], jrd[:, kin.dadr] @ dtheta[k]])
        ddtheta[k] = np.linalg.solve(j6, np.concatenate([np.zeros(3), ddpsi[k] * z]) - bias)
        jp[k] = ryaw @ j6[:3]
    a, b, c = _path_dynamics(theta, dtheta, ddtheta)
    for arr in (s, theta, dtheta, ddtheta, a, b, c, jp, margin, xyz):
        arr.setflags(write=False)
    return JointPath(s, theta, dtheta, ddtheta, a, b, c, jp, margin, xyz)


def _path_dynamics(theta, dtheta, ddtheta):
    """``a = M theta'``, ``b = M theta'' + C(theta, theta') theta'``, ``c = G`` at every knot (mj_inverse)."""
    m = _lwr_model()
    m0 = _lwr_model_no_gravity()
    d, d0 = mujoco.MjData(m), mujoco.MjData(m0)
    n = theta.shape[0]
    a, b, c = np.empty((n, 6)), np.empty((n, 6)), np.empty((n, 6))
    for k in range(n):
        d0.qpos[:] = theta[k]
        d0.qvel[:] = 0.0
        d0.qacc[:] = dtheta[k]
        mujoco.mj_inverse(m0, d0)
        a[k] = d0.qfrc_inverse
        d0.qvel[:] = dtheta[k]
        d0.qacc[:] = ddtheta[k]
        mujoco.mj_inverse(m0, d0)
        b[k] = d0.qfrc_inverse
        d.qpos[:] = theta[k]
        mujoco.mj_inverse(m, d)  # qvel = qacc = 0: gravity alone
        c[k] = d.qfrc_inverse
    return a, b, c


@functools.lru_cache(maxsize=1)
def _lwr_model() -> mujoco.MjModel:
    return lwr.load_lwr_model()


@functools.lru_cache(maxsize=1)
def _lwr_model_no_gravity() -> mujoco.MjModel:
    m = lwr.load_lwr_model()
    m.opt.gravity[:] = 0.0
    return m


def _fmt(p) -> str:
    return "[" + ", ".join(f"{float(x):.3f}" for x in p) + "]"


# ---------------------------------------------------------------------------- torques
@dataclass(frozen=True)
class LwrTorques:
    """The LWR's motion and torques along one run; arrays have n rows (one per sample).

    Attributes
    ----------
    t : ndarray (n,)
        Sample times [s] (the cable-lift simulation's).
    theta, dtheta, ddtheta : ndarray (n, 6)
        Joint angles, rates, accelerations [rad, rad/s, rad/s^2].
    tau_lm : ndarray (n, 6)
        Torques of the LWR alone [N*m].
    force : ndarray (n, 3)
        ``F``: force the robot exerts on the payload, world frame [N] (from the cable-lift run).
    tau : ndarray (n, 6)
        ``tau_lm + J_p^T F`` [N*m].
    jp : ndarray (n, 3, 6)
        Flange translational Jacobian, world frame [m/rad].
    """

    t: np.ndarray
    theta: np.ndarray
    dtheta: np.ndarray
    ddtheta: np.ndarray
    tau_lm: np.ndarray
    force: np.ndarray
    tau: np.ndarray
    jp: np.ndarray


def lwr_torques(path: JointPath, move, t, force, gravity: float) -> LwrTorques:
    """Joint motion and torques of the LWR along ``path`` for one run.

    Parameters
    ----------
    path : JointPath
    move : sim_backend.trajectory.TrapezoidalMove
        The run's payload move (gives ``s(t)``, ``s'(t)``, ``s''(t)``).
    t : ndarray of shape (n,)
        Sample times [s].
    force : ndarray of shape (n, 3)
        Force the robot exerts on the payload at ``t`` [N], world frame.
    gravity : float
        Gravitational acceleration [m/s^2] (along -z).
    """
    s, sd, sdd = move.profile(t)
    k = path.at(s)
    dtheta = k["dtheta"] * sd[:, None]
    ddtheta = k["dtheta"] * sdd[:, None] + k["ddtheta"] * (sd**2)[:, None]
    tau_lm = k["a"] * sdd[:, None] + k["b"] * (sd**2)[:, None] + (gravity / lwr.GRAVITY) * k["c"]
    tau = tau_lm + np.einsum("nki,nk->ni", k["jp"], force)
    return LwrTorques(np.asarray(t, dtype=float), k["theta"], dtheta, ddtheta, tau_lm,
                      np.asarray(force, dtype=float), tau, k["jp"])


def responses_of(result: LwrTorques, move, rated_torque, rated_speed) -> dict[str, float]:
    """The model's joint responses for one run (see :class:`CableLiftLwrBackend`)."""
    t = result.t
    util = np.abs(result.tau) / np.asarray(rated_torque)
    speed = np.abs(result.dtheta) / np.asarray(rated_speed)
    # the phases are contiguous in time: accelerating t <= t_a, braking to the stop, after it
    ends = np.searchsorted(t, [move.accel_time + 1e-12, move.motion_time + 1e-12], side="right")
    bounds = (0, int(ends[0]), int(ends[1]), t.size)
    peaks = np.full((len(PHASES), 6), math.nan)
    for k in range(len(PHASES)):
        if bounds[k + 1] > bounds[k]:
            peaks[k] = util[bounds[k]: bounds[k + 1]].max(axis=0)
    out: dict[str, float] = {f"torque_utilisation{i + 1}_{p}": float(peaks[k, i])
                             for i in range(6) for k, p in enumerate(PHASES)}
    # the first largest in the components' order (joint by joint, phase by phase)
    flat = np.where(np.isnan(peaks.T), -np.inf, peaks.T).ravel()
    best = int(np.argmax(flat))
    out["peak_torque_utilisation"] = float(util.max())
    out["limiting_joint"], out["limiting_phase"] = float(best // len(PHASES) + 1), float(best % len(PHASES) + 1)
    out["peak_speed_utilisation"] = float(speed.max())
    tau_peak, util_peak, speed_peak = np.abs(result.tau).max(axis=0), util.max(axis=0), speed.max(axis=0)
    for i in range(6):
        out[f"peak_tau{i + 1}"] = float(tau_peak[i])
        out[f"torque_utilisation{i + 1}"] = float(util_peak[i])
        out[f"speed_utilisation{i + 1}"] = float(speed_peak[i])
    return out


def trace_frame(result: LwrTorques, rated_torque, cable_trace=None):
    """A run's time history: one row per sample, SI units.

    Columns: ``t`` [s]; ``theta{i}`` [rad], ``theta{i}_dot`` [rad/s],
    ``theta{i}_ddot`` [rad/s^2]; ``tau{i}`` [N*m] (with the HOBM), ``tau{i}_lwr``
    [N*m] (the LWR alone), ``utilisation{i}`` [-] (``|tau_i| / rated_torque_i``),
    for joints i = 1..6; then the cable-lift trace's columns (``phi1``, ...,
    ``fx``, ``fy``, ``fz`` [N]: the force the robot exerts on the payload, ...).
    """
    import pandas as pd

    cols: dict[str, np.ndarray] = {"t": result.t}
    for name, arr in (("theta{}", result.theta), ("theta{}_dot", result.dtheta), ("theta{}_ddot", result.ddtheta),
                      ("tau{}", result.tau), ("tau{}_lwr", result.tau_lm)):
        cols.update({name.format(i + 1): arr[:, i] for i in range(6)})
    util = np.abs(result.tau) / np.asarray(rated_torque)
    cols.update({f"utilisation{i + 1}": util[:, i] for i in range(6)})
    frame = pd.DataFrame(cols)
    if cable_trace is not None:
        frame = pd.concat([frame, cable_trace.drop(columns=["t"]).reset_index(drop=True)], axis=1)
    return frame
