"""The LWR of Tables 2-3 carrying the swinging cable-lift HOBM: its joint torques against its ratings.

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

Units: SI throughout (m, rad, s, kg, N, N*m); rated speeds in rad/s.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import mujoco
import numpy as np

from sim_backend import cable_lift, lwr
from sim_backend.backend import Parameter, RunOutcome
from sim_backend.cable_lift import CableLiftBackend
from sim_backend.errors import ParameterError, TrajectoryError
from sim_backend.model import AnalysisDefaults, Model, Prepared, ReportSection, failed_outcome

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


# ---------------------------------------------------------------------------- the model
class CableLiftLwrBackend(Model):
    """The LWR carrying the cable-lift HOBM's payload, sized by its joint ratings (study model ``cable_lift_lwr``).

    Every cable-lift parameter applies as in ``cable_lift_hobm`` (the path, the
    HOBM, friction, the LWR's ``lwr_base`` and ``lwr_yaw``), plus the LWR's
    ratings ``rated_torque`` [N*m] and ``rated_speed`` [rad/s] (default a UR10
    CB3's) and ``lwr_singularity_margin``.

    Responses (utilisations are ``|tau_i(t)| / rated_torque_i``, [-]):

    * ``peak_torque_utilisation``: the largest utilisation over joints and the
      cycle; exactly the largest of the 18 components
      ``torque_utilisation{i}_{accelerating|braking|after_stop}`` (joint i, phase;
      declared in :attr:`maxima`);
    * ``limiting_joint`` (1-6) and ``limiting_phase`` (1 accelerating, 2 braking,
      3 after the stop): where that largest utilisation falls, coded [-];
    * ``peak_tau{i}`` [N*m], ``torque_utilisation{i}`` [-], ``speed_utilisation{i}``
      (``|theta_i'| / rated_speed_i``) [-] per joint, ``peak_speed_utilisation`` [-];
    * the cable-lift responses (``peak_effort`` [N] and its phase peaks), and
      ``proxy_utilisation`` = ``peak_effort / proxy_force`` [-], for comparison with
      the paper's 120 N proxy.
    """

    name = "cable_lift_lwr"
    version = VERSION
    readmes = ("models/cable_lift_lwr/README.md", "models/cable_lift_hobm/README.md", "models/lwr6/README.md")
    parameters = PARAMETERS
    responses = RESPONSES
    labels = {
        "peak_torque_utilisation": "peak joint torque utilisation",
        "peak_speed_utilisation": "peak joint speed utilisation",
        "limiting_joint": "limiting joint (1-6)",
        "limiting_phase": "limiting phase (1 accel., 2 braking, 3 after stop)",
        "proxy_utilisation": "peak effort / proxy force",
        **{f"peak_tau{i}": f"peak torque of LWR joint {i}" for i in range(1, 7)},
        **{f"torque_utilisation{i}": f"torque utilisation of joint {i}" for i in range(1, 7)},
        **{f"speed_utilisation{i}": f"speed utilisation of joint {i}" for i in range(1, 7)},
        **{f"torque_utilisation{i}_{p}": f"torque utilisation of joint {i}, {p.replace('_', ' ')}"
           for i in range(1, 7) for p in PHASES},
        **CableLiftBackend.labels,
    }
    sources = (cable_lift.MODEL_XML, lwr.LWR_XML)
    capabilities = frozenset({"simulate", "trace", "export_mjcf", "task", "events"})
    maxima = {"peak_torque_utilisation": COMPONENTS, **CableLiftBackend.maxima}
    #: the largest acceleration keeping every joint at or below its rated torque
    analysis_defaults = AnalysisDefaults(target=1.0, solve="acceleration", side="upper", tune="friction",
                                         response="peak_torque_utilisation")
    #: the joints against their ratings, the limit map and the 120 N proxy beside them
    report_sections = (
        ReportSection("joint_utilisation", responses=tuple(f"torque_utilisation{i}" for i in range(1, 7)),
                      roles={"overall": "peak_torque_utilisation", "joint": "limiting_joint",
                             "phase": "limiting_phase", "proxy": "proxy_utilisation"},
                      trace={**{f"utilisation{i}": "-" for i in range(1, 7)},
                             **{f"tau{i}": "N*m" for i in range(1, 7)}}),
    )

    def __init__(self):
        self._cable = CableLiftBackend()

    # ------------------------------------------------------------------ hooks
    def _engine_version(self) -> str:
        return mujoco.__version__

    def _resolve(self, values: Mapping[str, Any], source: str) -> dict[str, Any]:
        return resolve(values, source)

    def _check(self, v: Mapping[str, Any]) -> None:
        cable_lift.check_path(v)
        joint_path(v)

    def check_study(self, fixed, factor_parameters, responses):
        return self._cable.check_study(fixed, factor_parameters, responses)

    def _run_bytes(self, v):
        need, key, why = self._cable._run_bytes(v)
        # ~1 kB per step besides the cable lift's 160 B: 54 spline columns, the joint arrays, the trace
        return need * 7, key, why

    def _task(self, v: Mapping[str, Any]) -> dict:
        return self._cable._task(v)

    def _events(self, v: Mapping[str, Any]) -> dict[str, float]:
        return self._cable._events(v)

    def _mjcf(self, v: Mapping[str, Any]) -> str:
        """The LWR and the HOBM joined at the flange (:func:`joined_mjcf`), every per-run value
        in the file and keyframe ``start`` on the path; the torques are not in the file."""
        return joined_mjcf(v)

    # ------------------------------------------------------------------ runs
    def run_batch(self, prepared: Prepared, points: Sequence[Mapping[str, Any]], nthread: int = 1,
                  traces: bool = False) -> list[RunOutcome]:
        """Simulate the cable lift for every point (batched), then the LWR's torques of each."""
        outcomes: list[RunOutcome | None] = [None] * len(points)
        todo: list[tuple[int, dict, JointPath]] = []
        for i, point in enumerate(points):
            try:
                v = resolve({**prepared.fixed, **point}, f"run {i}")
                cable_lift.check_path(v, f"run {i}")
                todo.append((i, v, joint_path(v)))
            except (ParameterError, TrajectoryError) as exc:
                outcomes[i] = failed_outcome(RESPONSES, str(exc))
        if todo:
            fixed = {k: x for k, x in prepared.fixed.items() if k in _CABLE}
            cable_points = [{k: x for k, x in points[i].items() if k in _CABLE} for i, _, _ in todo]
            cprep = Prepared(fixed, cable_lift.resolve(fixed, "fixed parameters"), "")
            runs = self._cable.run_batch(cprep, cable_points, nthread, traces=True)
            for (i, v, path), run in zip(todo, runs):
                outcomes[i] = self._one(v, path, run, traces)
        return outcomes  # type: ignore[return-value]

    def _one(self, v, path: JointPath, run: RunOutcome, traces: bool) -> RunOutcome:
        if run.status != "done":
            return failed_outcome(RESPONSES, run.reason)
        trace = run.extra["trace"]
        t = trace["t"].to_numpy()
        force = np.column_stack([trace[c].to_numpy() for c in ("fx", "fy", "fz")])
        move = cable_lift.move_of(v)
        result = lwr_torques(path, move, t, force, v["gravity"])
        responses = {**responses_of(result, move, v["rated_torque"], v["rated_speed"]), **run.responses}
        responses["proxy_utilisation"] = run.responses["peak_effort"] / v["proxy_force"]
        # a run without a dwell has no after-stop phase: those peaks are NaN by definition
        if not all(math.isfinite(x) for k, x in responses.items() if not k.endswith("after_stop")):
            return failed_outcome(RESPONSES, "non-finite joint torque")
        extra = {k: x for k, x in run.extra.items() if k != "trace"}
        if traces:
            extra["trace"] = trace_frame(result, v["rated_torque"], trace)
        return RunOutcome("done", responses, "", steps=run.steps, extra=extra)


# ---------------------------------------------------------------------------- forward check
#: prefix of the LWR's element names inside the joined model
LWR_PREFIX = "lwr/"


def joined_spec(v: Mapping[str, Any]) -> mujoco.MjSpec:
    """The LWR and the cable-lift HOBM in one model, the payload joined to the flange (ball).

    The cable-lift model of the point (:func:`sim_backend.cable_lift.build_spec`,
    with its friction, damping and balancer tension) with the payload made a free
    body of mass ``payload_mass`` (a point mass: 1e-6 kg*m^2 moments) instead of a
    mocap body, the LWR of ``lwr6.xml`` attached at ``lwr_base`` turned by
    ``lwr_yaw`` (names prefixed :data:`LWR_PREFIX`), a ``connect`` (ball) equality
    ``flange_payload`` between the flange site and the payload's ``grip`` site (only
    forces pass, as the model assumes), and
    ``motor`` actuators ``motor1..6`` on the LWR's joints (ctrl = torque [N*m]).
    """
    spec = cable_lift.build_spec(v)
    spec.joint("phi1").frictionloss = v["friction1"]
    spec.joint("phi2").frictionloss = v["friction2"]
    spec.joint("phi1").damping[0] = v["damping1"]
    spec.joint("phi2").damping[0] = v["damping2"]
    spec.actuator("balancer").biasprm[0] = -v["payload_mass"] * v["gravity"]
    payload = spec.body("payload")
    payload.mocap = False
    payload.pos = list(v["start"])
    payload.add_freejoint(name="payload_free")
    payload.explicitinertial = True
    payload.mass = v["payload_mass"]
    payload.inertia = [1e-6, 1e-6, 1e-6]
    payload.ipos = [0.0, 0.0, 0.0]  # the mass at the grip (the frame's origin)
    payload.iquat = [1.0, 0.0, 0.0, 0.0]
    robot = mujoco.MjSpec.from_file(str(lwr.LWR_XML))
    robot.option.timestep = spec.option.timestep  # the cable lift's step for both (no attach conflict)
    half = 0.5 * v["lwr_yaw"]
    frame = spec.worldbody.add_frame(pos=list(v["lwr_base"]), quat=[math.cos(half), 0.0, 0.0, math.sin(half)])
    frame.attach_body(robot.body("base"), LWR_PREFIX, "")
    spec.add_equality(name="flange_payload", type=mujoco.mjtEq.mjEQ_CONNECT, objtype=mujoco.mjtObj.mjOBJ_SITE,
                      name1=LWR_PREFIX + lwr.FLANGE_SITE, name2="grip")
    for j in lwr.JOINTS:
        spec.add_actuator(name="motor" + j.removeprefix("joint"), target=LWR_PREFIX + j,
                          trntype=mujoco.mjtTrn.mjTRN_JOINT, gainprm=[1.0] + [0.0] * 9)
    return spec


def start_qpos(m: mujoco.MjModel, v: Mapping[str, Any], theta0=None) -> np.ndarray:
    """The joined model's state at t = 0 (qpos of shape (nq,)): the LWR at the start of its joint
    path (or ``theta0`` [rad]), the HOBM's tip above the start point, the payload at the flange."""
    d = mujoco.MjData(m)
    theta0 = joint_path(v).theta[0] if theta0 is None else theta0
    d.qpos[[m.joint(LWR_PREFIX + j).qposadr[0] for j in lwr.JOINTS]] = theta0
    d.qpos[[m.joint(j).qposadr[0] for j in ("phi1", "phi2")]] = cable_lift.check_path(v)
    mujoco.mj_kinematics(m, d)
    flange = m.site(LWR_PREFIX + lwr.FLANGE_SITE).id
    pq = m.joint("payload_free").qposadr[0]
    d.qpos[pq: pq + 3] = d.site_xpos[flange]
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, d.site_xmat[flange])
    d.qpos[pq + 3: pq + 7] = quat  # the grip site sits at the payload's origin, unrotated
    return d.qpos.copy()


def joined_mjcf(v: Mapping[str, Any]) -> str:
    """The joined model of a point (:func:`joined_spec`) as self-contained MJCF, keyframe ``start`` at t = 0."""
    spec = joined_spec(v)
    qpos = start_qpos(spec.compile(), v)
    key = spec.add_key()
    key.name = "start"
    key.qpos = qpos.tolist()
    return spec.to_xml()


@dataclass(frozen=True)
class JoinedCheck:
    """Forward simulation of the joined LWR + HOBM driven by the model's torques.

    Attributes
    ----------
    t : ndarray (n,)
        Sample times [s].
    flange_error : ndarray (n,)
        Distance of the simulated flange from the planned payload path [m].
    joint_gap : ndarray (n,)
        Distance between the flange and the payload's grip (constraint violation) [m].
    phi_error : ndarray (n, 2)
        Simulated minus cable-lift HOBM joint angles [rad].
    feedback : ndarray (n,)
        Largest |PD torque| over the six joints [N*m].
    torque : ndarray (n, 6)
        The model's feed-forward torques ``tau`` [N*m].
    """

    t: np.ndarray
    flange_error: np.ndarray
    joint_gap: np.ndarray
    phi_error: np.ndarray
    feedback: np.ndarray
    torque: np.ndarray


def simulate_joined(params: Mapping[str, Any] | None = None, bandwidth: float = 20.0,
                    feed_forward: str = "tau", integrator: str = "implicitfast",
                    solref: float | None = None, solimp=None, payload_share: float = 1.0) -> JoinedCheck:
    """Forward-simulate the joined model (:func:`joined_spec`) with the model's torques.

    Each step the LWR's motors get the run's ``tau(t_k)`` (``feed_forward="tau"``;
    ``"tau_lwr"`` feeds the LWR-alone torques, a control experiment) plus a weak
    joint PD ``w^2 M_d (theta_plan - theta) + 2 w M_d (theta'_plan - theta')``, with
    ``M_d`` the diagonal of the LWR's inertia with the payload reflected at the
    start. The PD is there because the LWR is open-loop unstable under gravity
    (see docs/coupled.md): without it round-off alone would grow. The same time step
    and integrator as the cable-lift run; the weld's time constant is two steps.
    """
    v = resolve(params or {})
    run = CableLiftLwrBackend().simulate(dict(params or {}))
    if run.status != "done":
        raise TrajectoryError(run.reason)
    tr = run.extra["trace"]
    t = tr["t"].to_numpy()
    theta = tr[[f"theta{i}" for i in range(1, 7)]].to_numpy()
    dtheta = tr[[f"theta{i}_dot" for i in range(1, 7)]].to_numpy()
    ff = tr[[f"tau{i}{'_lwr' if feed_forward == 'tau_lwr' else ''}" for i in range(1, 7)]].to_numpy()
    spec = joined_spec(v)
    spec.equality("flange_payload").solref = [solref or 2.0 * v["timestep"], 1.0]
    if solimp is not None:
        spec.equality("flange_payload").solimp = list(solimp)
    spec.option.integrator = getattr(mujoco.mjtIntegrator, "mjINT_" + integrator.upper())
    m = spec.compile()
    d = mujoco.MjData(m)
    lq = np.array([m.joint(LWR_PREFIX + j).qposadr[0] for j in lwr.JOINTS])
    lv = np.array([m.joint(LWR_PREFIX + j).dofadr[0] for j in lwr.JOINTS])
    hq = np.array([m.joint(j).qposadr[0] for j in ("phi1", "phi2")])
    pq = m.joint("payload_free").qposadr[0]
    flange = m.site(LWR_PREFIX + lwr.FLANGE_SITE).id
    grip = m.site("grip").id
    motors = np.array([m.actuator("motor" + j.removeprefix("joint")).id for j in lwr.JOINTS])
    d.qpos[:] = start_qpos(m, v, theta[0])
    mujoco.mj_forward(m, d)
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    jp = np.zeros((3, m.nv))
    mujoco.mj_jacSite(m, d, jp, None, flange)
    jl = jp[:, lv]
    md = np.diag(full[np.ix_(lv, lv)] + payload_share * v["payload_mass"] * jl.T @ jl)
    kp, kd = bandwidth**2 * md, 2.0 * bandwidth * md
    planned = cable_lift.move_of(v).sample(t)[0]
    phi_sim = tr[["phi1", "phi2"]].to_numpy()
    n = t.size
    ferr, gap, fb = np.empty(n), np.empty(n), np.zeros(n)
    perr = np.empty((n, 2))
    for k in range(n):
        ferr[k] = np.linalg.norm(d.site_xpos[flange] - planned[k])
        gap[k] = np.linalg.norm(d.site_xpos[flange] - d.site_xpos[grip])
        perr[k] = d.qpos[hq] - phi_sim[k]
        if k == n - 1:
            break
        pd = kp * (theta[k] - d.qpos[lq]) + kd * (dtheta[k] - d.qvel[lv])
        fb[k] = np.abs(pd).max()
        d.ctrl[motors] = ff[k] + pd
        mujoco.mj_step(m, d)
        if not np.all(np.isfinite(d.qpos)):
            raise FloatingPointError(f"joined simulation diverged at t = {t[k]:.4f} s")
    return JoinedCheck(t, ferr, gap, perr, fb, ff)
