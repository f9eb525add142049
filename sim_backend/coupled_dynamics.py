"""The coupled method's per-sample MuJoCo work, done once per model and then as array algebra.

The §4 method (:mod:`sim_backend.coupled_method`) needs, at every sample of the
trajectory, the LWR's inverse dynamics and flange Jacobians and the HOBM's inverse
dynamics. Evaluated one state at a time through MuJoCo's Python calls that is a few
hundred calls per run, and the calls' own overhead is most of a run's cost. Both arms
have a structure that makes the per-sample calls unnecessary:

* **The LWR turns only joint 1** (the trajectory holds ``theta2..6``), and joint 1's axis
  is vertical and fixed, parallel to gravity. Turning the whole arm about that axis
  changes no joint-space quantity, so with ``theta1'`` and ``theta1''`` the only rates,
  ``tau_lm = a theta1'' + c theta1'^2 + d theta1' + g`` with constant ``a`` (the first
  column of the mass matrix), ``c`` (centripetal), ``d`` (anything linear in the rate,
  such as joint damping) and ``g`` (gravity). The flange's position and Jacobian are
  those at ``theta1 = 0`` rotated about the axis, and ``J' theta' = theta1'^2 K J[:, 0]``
  (``K`` the axis' cross-product matrix).
* **The HOBM's links 1-2 turn about vertical axes and link 3 slides vertically**, so its
  dynamics depend on ``phi2`` alone: ``M(phi2) = M0 + Mc cos phi2 + Ms sin phi2``
  (the parallel-axis terms of the links beyond the elbow), and the bias is the
  Christoffel form of ``M'``: ``phi2' M' phi' - e2 (phi'^T M' phi') / 2``, plus the
  constant gravity load (zero when balanced). Its payload point is the 2R tip in the
  plane and the slide coordinate in height (:mod:`sim_backend.kinematics`).

MuJoCo still does every dynamics computation: the constants come from ``mj_inverse``,
``mj_fullM``, ``mj_jacSite`` on the model, and each identified structure is checked
against MuJoCo at off-reference probe states before it is used (:data:`PROBE_TOLERANCE`).
A model the structure does not fit (a joint spring, a tilted axis, damping that
depends on the angle) fails its probe, and the caller evaluates it sample by sample.
Units: SI (m, rad, s, kg, N, N*m).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from sim_backend import kinematics

#: largest difference between a structure's prediction and MuJoCo's own evaluation at a probe
#: state, relative to the largest magnitude involved (plus 1 for quantities near zero): well
#: above the rounding of the identification (~1e-15) and far below any modelling difference
PROBE_TOLERANCE = 1e-10


def _close(a, b) -> bool:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    scale = 1.0 + max(float(np.abs(a).max(initial=0.0)), float(np.abs(b).max(initial=0.0)))
    return bool(np.all(np.isfinite(a))) and float(np.abs(a - b).max(initial=0.0)) <= PROBE_TOLERANCE * scale


def _cross(axis: np.ndarray) -> np.ndarray:
    """The cross-product matrix ``K`` of ``axis`` (``K v = axis x v``)."""
    return np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])


def _rotations(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """The rotations about the unit ``axis`` by each ``angle``: shape (n, 3, 3) (scipy's rotation vectors)."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_rotvec(np.outer(np.asarray(angle, dtype=float), axis)).as_matrix()


# ---------------------------------------------------------------------------- LWR
@dataclass(frozen=True)
class LwrSweep:
    """The LWR turning joint 1 only, about a vertical axis, in the pose ``rest``.

    Attributes
    ----------
    rest : ndarray (6,)
        Joint angles with ``theta1 = 0`` [rad].
    axis, anchor : ndarray (3,)
        Joint 1's world axis (unit) and a point on it [m].
    cross : ndarray (3, 3)
        The axis' cross-product matrix ``K`` (``K v = axis x v``).
    xyz0 : ndarray (3,)
        Flange position at ``rest`` [m].
    jac0 : ndarray (3, 6)
        Flange translational Jacobian at ``rest`` [m/rad].
    a, c, d, g : ndarray (6,)
        ``tau_lm = a theta1'' + c theta1'^2 + d theta1' + g`` [N*m per rad/s^2, per (rad/s)^2,
        per rad/s, N*m].
    """

    rest: np.ndarray
    axis: np.ndarray
    anchor: np.ndarray
    cross: np.ndarray
    xyz0: np.ndarray
    jac0: np.ndarray
    a: np.ndarray
    c: np.ndarray
    d: np.ndarray
    g: np.ndarray

    def evaluate(self, theta1, rate, accel):
        """Flange position, Jacobian, velocity, acceleration and ``tau_lm`` at each sample.

        Returns ``xyz`` (n, 3) [m], ``jac`` (n, 3, 6) [m/rad], ``dxyz`` (n, 3) [m/s],
        ``ddxyz`` (n, 3) [m/s^2], ``tau_lm`` (n, 6) [N*m].
        """
        theta1 = np.asarray(theta1, dtype=float)
        rate = np.asarray(rate, dtype=float)
        accel = np.asarray(accel, dtype=float)
        rot = _rotations(self.axis, theta1 - self.rest[0])
        xyz = self.anchor + np.matmul(rot, (self.xyz0 - self.anchor)[:, None])[..., 0]
        jac = np.matmul(rot, self.jac0)
        col = jac[:, :, 0]
        dxyz = col * rate[:, None]
        ddxyz = col * accel[:, None] + (col @ self.cross.T) * (rate * rate)[:, None]
        tau = (np.outer(accel, self.a) + np.outer(rate * rate, self.c) + np.outer(rate, self.d)
               + self.g)
        return xyz, jac, dxyz, ddxyz, tau


def lwr_states(model: mujoco.MjModel, site: int, q, qd, qdd):
    """MuJoCo's own per-sample evaluation: ``xyz, jac, dxyz, ddxyz, tau_lm`` as in :meth:`LwrSweep.evaluate`."""
    q, qd, qdd = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (q, qd, qdd))
    n = q.shape[0]
    d = mujoco.MjData(model)
    body = model.site_bodyid[site]
    xyz = np.empty((n, 3))
    jac = np.zeros((n, 3, model.nv))
    jdot = np.zeros((n, 3, model.nv))
    tau = np.empty((n, model.nv))
    for k in range(n):
        d.qpos[:], d.qvel[:], d.qacc[:] = q[k], qd[k], qdd[k]
        mujoco.mj_inverse(model, d)  # positions, velocities and the torques: all the Jacobians need
        tau[k] = d.qfrc_inverse
        xyz[k] = d.site_xpos[site]
        mujoco.mj_jacSite(model, d, jac[k], None, site)
        mujoco.mj_jacDot(model, d, jdot[k], None, xyz[k], body)
    dxyz = matvec(jac, qd)
    ddxyz = matvec(jac, qdd) + matvec(jdot, qd)
    return xyz, jac, dxyz, ddxyz, tau


def matvec(a: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``a[k] @ x[k]`` for every k (matmul's own products, so each row's sums are a single product's)."""
    return np.matmul(a, x[..., None])[..., 0]


def lwr_sweep(model: mujoco.MjModel, site: int, rest) -> LwrSweep | None:
    """Identify :class:`LwrSweep` for ``model`` in pose ``rest`` (``rest[0]`` is replaced by 0).

    Returns None when MuJoCo's evaluation at the probe states differs from the structure's
    (see :data:`PROBE_TOLERANCE`): the caller then evaluates sample by sample.
    """
    rest = np.array(rest, dtype=float)
    rest[0] = 0.0
    zero = np.zeros(model.nv)
    e1 = np.zeros(model.nv)
    e1[0] = 1.0
    q = np.tile(rest, (4, 1))
    qd = np.array([zero, zero, e1, -e1])
    qdd = np.array([zero, e1, zero, zero])
    xyz, jac, _, _, tau = lwr_states(model, site, q, qd, qdd)
    d = mujoco.MjData(model)
    d.qpos[:] = rest
    mujoco.mj_kinematics(model, d)
    axis = np.array(d.xaxis[model.jnt_dofadr.argmin()], dtype=float)  # joint 1 (dof 0)
    axis /= np.linalg.norm(axis)
    anchor = np.array(d.xanchor[model.jnt_dofadr.argmin()], dtype=float)
    g = tau[0]
    sweep = LwrSweep(
        rest=rest, axis=axis, anchor=anchor,
        cross=_cross(axis),
        xyz0=xyz[0], jac0=jac[0], a=tau[1] - g, c=0.5 * (tau[2] + tau[3]) - g, d=0.5 * (tau[2] - tau[3]), g=g,
    )
    # probes away from the reference: other angles (both signs), rates and accelerations together
    pq = np.tile(rest, (2, 1))
    pq[:, 0] = [0.9, -2.3]
    pqd = np.zeros((2, model.nv))
    pqd[:, 0] = [1.3, -0.7]
    pqdd = np.zeros((2, model.nv))
    pqdd[:, 0] = [-2.1, 3.4]
    want = lwr_states(model, site, pq, pqd, pqdd)
    got = sweep.evaluate(pq[:, 0], pqd[:, 0], pqdd[:, 0])
    return sweep if all(_close(w, x) for w, x in zip(want, got)) else None


# ---------------------------------------------------------------------------- HOBM
@dataclass(frozen=True)
class HobmDynamics:
    """The HOBM's joint loads as a function of ``phi2`` alone.

    ``tau_H = M(phi2) phi'' + phi2' M'(phi2) phi' - e2 (phi'^T M'(phi2) phi') / 2 + g``
    with ``M = m0 + mc cos phi2 + ms sin phi2`` [kg m^2, kg m, kg] and ``g`` [N*m, N*m, N].
    """

    m0: np.ndarray
    mc: np.ndarray
    ms: np.ndarray
    g: np.ndarray

    def loads(self, phi, dphi, ddphi) -> np.ndarray:
        """Joint loads (n, 3) [N*m, N*m, N] at states ``phi, dphi, ddphi`` (each (n, 3))."""
        c, s = np.cos(phi[:, 1])[:, None, None], np.sin(phi[:, 1])[:, None, None]
        mass = self.m0 + c * self.mc + s * self.ms
        slope = c * self.ms - s * self.mc
        slope_rate = matvec(slope, dphi)
        tau = matvec(mass, ddphi) + dphi[:, 1:2] * slope_rate + self.g
        tau[:, 1] -= 0.5 * np.einsum("ki,ki->k", dphi, slope_rate)
        return tau


def hobm_states(model: mujoco.MjModel, phi, dphi, ddphi) -> np.ndarray:
    """MuJoCo's own per-sample ``mj_inverse``: joint loads (n, 3) at each state."""
    phi, dphi, ddphi = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (phi, dphi, ddphi))
    d = mujoco.MjData(model)
    tau = np.empty((phi.shape[0], model.nv))
    for k in range(phi.shape[0]):
        d.qpos[:], d.qvel[:], d.qacc[:] = phi[k], dphi[k], ddphi[k]
        mujoco.mj_inverse(model, d)
        tau[k] = d.qfrc_inverse
    return tau


def _hobm_probes(s_mid: float):
    """Off-reference HOBM states (both elbow signs, every rate and acceleration at once): ``phi, dphi, ddphi``."""
    phi = np.array([[0.4, 1.1, s_mid], [-1.9, -2.2, s_mid], [2.6, -0.6, s_mid]])
    dphi = np.array([[0.7, -1.2, 0.5], [-0.3, 0.9, -0.8], [1.5, 0.4, 0.2]])
    ddphi = np.array([[-2.0, 3.0, 1.0], [1.2, -0.5, 2.5], [0.3, 0.8, -1.7]])
    return phi, dphi, ddphi


def hobm_dynamics(model: mujoco.MjModel, s_mid: float) -> HobmDynamics | None:
    """Identify :class:`HobmDynamics` of the 3-joint HOBM ``model`` (slide at ``s_mid`` [m]).

    Returns None when MuJoCo's ``mj_inverse`` at the probe states differs from it.
    """
    if model.nv != 3:
        return None
    d = mujoco.MjData(model)
    full = []
    for phi2 in (0.0, 0.5 * np.pi, np.pi):
        d.qpos[:] = [0.0, phi2, s_mid]
        d.qvel[:] = 0.0
        d.qacc[:] = 0.0
        mujoco.mj_inverse(model, d)
        m = np.zeros((3, 3))
        mujoco.mj_fullM(model, d, m)
        full.append(m)
    g = hobm_states(model, [0.0, 0.0, s_mid], np.zeros(3), np.zeros(3))[0]
    m0 = 0.5 * (full[0] + full[2])
    dyn = HobmDynamics(m0=m0, mc=0.5 * (full[0] - full[2]), ms=full[1] - m0, g=g)
    phi, dphi, ddphi = _hobm_probes(s_mid)
    return dyn if _close(hobm_states(model, phi, dphi, ddphi), dyn.loads(phi, dphi, ddphi)) else None


def hobm_jacobian(phi, l1: float, l2: float) -> np.ndarray:
    """The payload point's Jacobian ``J_H`` (n, 3, 3) in closed form [m/rad, m/m].

    The point is the 2R tip ``base + l1 u(phi1) + l2 u(phi1 + phi2)`` in the plane and the
    slide coordinate ``s`` in height.
    """
    jac = np.zeros((phi.shape[0], 3, 3))
    jac[:, :2, :2] = kinematics.jacobian(phi[:, 0], phi[:, 1], l1, l2)
    jac[:, 2, 2] = 1.0
    return jac


def hobm_bias(phi, dphi, l1: float, l2: float) -> np.ndarray:
    """``J_H' phi'`` (n, 3) in closed form: ``-l1 u(phi1) phi1'^2 - l2 u(phi1 + phi2) (phi1' + phi2')^2``
    in the plane, 0 in height [m/s^2]."""
    a1, a12 = phi[:, 0], phi[:, 0] + phi[:, 1]
    w1, w12 = dphi[:, 0] ** 2, (dphi[:, 0] + dphi[:, 1]) ** 2
    bias = np.zeros((phi.shape[0], 3))
    bias[:, 0] = -l1 * np.cos(a1) * w1 - l2 * np.cos(a12) * w12
    bias[:, 1] = -l1 * np.sin(a1) * w1 - l2 * np.sin(a12) * w12
    return bias


def hobm_jacobians_mujoco(model: mujoco.MjModel, site: int, phi, dphi):
    """MuJoCo's ``mj_jacSite`` / ``mj_jacDot`` at each state: ``J_H`` (n, 3, 3) and ``J_H' phi'`` (n, 3)."""
    phi, dphi = np.atleast_2d(phi), np.atleast_2d(dphi)
    d = mujoco.MjData(model)
    body = model.site_bodyid[site]
    n = phi.shape[0]
    jac = np.zeros((n, 3, 3))
    jdot = np.zeros((n, 3, 3))
    for k in range(n):
        d.qpos[:], d.qvel[:] = phi[k], dphi[k]
        mujoco.mj_kinematics(model, d)
        mujoco.mj_comPos(model, d)
        mujoco.mj_comVel(model, d)
        mujoco.mj_jacSite(model, d, jac[k], None, site)
        mujoco.mj_jacDot(model, d, jdot[k], None, d.site_xpos[site].copy(), body)
    return jac, matvec(jdot, dphi)


def hobm_kinematics_hold(model: mujoco.MjModel, site: int, l1: float, l2: float, s_mid: float) -> bool:
    """Whether :func:`hobm_jacobian` and :func:`hobm_bias` agree with MuJoCo's of ``model`` at probe states."""
    phi, dphi, _ = _hobm_probes(s_mid)
    jac, bias = hobm_jacobians_mujoco(model, site, phi, dphi)
    return _close(jac, hobm_jacobian(phi, l1, l2)) and _close(bias, hobm_bias(phi, dphi, l1, l2))
