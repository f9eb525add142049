"""The LWR's kinematics for the workspace analysis: forward kinematics, the flange Jacobian's
inverse condition number and the damped-least-squares inverse kinematics along a path.

Part of :mod:`sim_backend.workspace` (see its docstring for the task dict and the margins).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from sim_backend.errors import ParameterError
from sim_backend import kinematics


class LwrKinematics:
    """Flange pose, Jacobian, margin and inverse kinematics of the LWR model.

    Parameters
    ----------
    model : mujoco.MjModel, optional
        A model with hinges ``joint1``..``joint6`` and a site ``flange``;
        default :func:`sim_backend.lwr.load_lwr_model`.
    length : float, optional
        Characteristic length ``L`` scaling the translational Jacobian rows [m];
        default ``|a2| + |a3|`` of Table 2.
    """

    def __init__(self, model=None, length: float | None = None):
        import mujoco

        from sim_backend import lwr

        self._mj = mujoco
        self.model = lwr.load_lwr_model() if model is None else model
        self.data = mujoco.MjData(self.model)
        self.site = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, lwr.FLANGE_SITE)
        if self.site < 0:
            raise ParameterError(f"the LWR model has no site {lwr.FLANGE_SITE!r}")
        jids = [mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in lwr.JOINTS]
        if min(jids) < 0:
            raise ParameterError(f"the LWR model lacks one of the joints {', '.join(lwr.JOINTS)}")
        self.qadr = np.array([self.model.jnt_qposadr[j] for j in jids])
        self.dadr = np.array([self.model.jnt_dofadr[j] for j in jids])
        rng = np.array([self.model.jnt_range[j] for j in jids], dtype=float)
        limited = np.array([bool(self.model.jnt_limited[j]) for j in jids])
        self.lower = np.where(limited, rng[:, 0], -np.inf)
        self.upper = np.where(limited, rng[:, 1], np.inf)
        self.length = float(length) if length is not None else float(abs(lwr.DH[1, 0]) + abs(lwr.DH[2, 0]))
        self.paper_pose = np.asarray(lwr.PAPER_POSE, dtype=float)
        self._jp = np.zeros((3, self.model.nv))
        self._jr = np.zeros((3, self.model.nv))

    def pose(self, q) -> tuple[np.ndarray, np.ndarray]:
        """Flange position (3,) [m] and rotation matrix (3, 3) in the base frame for joints ``q`` (6,)."""
        self.data.qpos[self.qadr] = q
        self._mj.mj_kinematics(self.model, self.data)
        return self.data.site_xpos[self.site].copy(), self.data.site_xmat[self.site].reshape(3, 3).copy()

    def positions(self, q) -> np.ndarray:
        """Flange positions (n, 3) [m] in the base frame for many joint vectors ``q`` (n, 6) at once.

        MuJoCo's forward kinematics (``mj_kinematics``) of the serial chain from
        the world to the flange site, evaluated in numpy over the whole batch: each
        body's frame is its parent's composed with the body's offset and the
        rotation of its hinges about their axes through their anchors, by
        ``q - qpos0``. It agrees with :meth:`pose` to rounding (tests); a model with
        other joint types is evaluated point by point with :meth:`pose`.
        """
        q = np.atleast_2d(np.asarray(q, dtype=float))
        m = self.model
        chain = []
        b = int(m.site_bodyid[self.site])
        while b > 0:
            chain.append(b)
            b = int(m.body_parentid[b])
        chain.reverse()
        joints = [j for j in range(m.njnt) if m.jnt_bodyid[j] in chain]
        hinge = int(self._mj.mjtJoint.mjJNT_HINGE)
        if any(int(m.jnt_type[j]) != hinge for j in joints) or any(int(m.body_mocapid[c]) >= 0 for c in chain):
            return np.array([self.pose(qi)[0] for qi in q])
        full = np.tile(np.asarray(m.qpos0, dtype=float), (q.shape[0], 1))
        full[:, self.qadr] = q
        n = q.shape[0]
        pos = np.zeros((n, 3))
        rot = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
        for body in chain:
            pos = pos + rot @ m.body_pos[body]
            rot = rot @ _quat_matrix(m.body_quat[body])
            for j in (j for j in joints if m.jnt_bodyid[j] == body):
                anchor = pos + rot @ m.jnt_pos[j]
                a = int(m.jnt_qposadr[j])
                rot = rot @ _axis_angle_matrix(m.jnt_axis[j], full[:, a] - m.qpos0[a])
                pos = anchor - rot @ m.jnt_pos[j]
        return pos + rot @ m.site_pos[self.site]

    def jacobian(self, q) -> np.ndarray:
        """Flange Jacobian ``[J_p; J_r]`` of shape (6, 6) [m/rad; -] at joints ``q``."""
        self.data.qpos[self.qadr] = q
        self._mj.mj_kinematics(self.model, self.data)
        self._mj.mj_comPos(self.model, self.data)
        self._mj.mj_jacSite(self.model, self.data, self._jp, self._jr, self.site)
        return np.vstack([self._jp[:, self.dadr], self._jr[:, self.dadr]])

    def margin(self, q) -> float:
        """Inverse condition number of ``[J_p / L; J_r]`` at joints ``q`` [-]."""
        j = self.jacobian(q)
        j[:3] /= self.length
        s = np.linalg.svd(j, compute_uv=False)
        return float(s[-1] / s[0])

    def solve(self, q0, target_p, target_r=None, *, damping: float = 1e-3, max_iter: int = 200,
              tol: float = 1e-7) -> tuple[np.ndarray, float, bool]:
        """Damped-least-squares inverse kinematics from ``q0``.

        Parameters
        ----------
        q0 : array_like of shape (6,)
            Seed joints [rad]; the solution stays on its branch.
        target_p : array_like of shape (3,)
            Flange position in the base frame [m].
        target_r : ndarray of shape (3, 3), optional
            Flange orientation to hold; None solves for the position only
            (the minimum-norm step keeps the solution near the seed).

        Returns
        -------
        q : ndarray of shape (6,)
            Joints [rad] within the joint limits.
        error : float
            Remaining position error [m] plus ``L`` times the orientation error [rad].
        ok : bool
            Whether the error fell below ``tol`` [m].
        """
        from scipy.spatial.transform import Rotation

        q = np.array(q0, dtype=float)
        target_p = np.asarray(target_p, dtype=float)
        n_rows = 3 if target_r is None else 6
        err = math.inf
        for _ in range(max_iter):
            p, r = self.pose(q)
            e = target_p - p
            if target_r is not None:
                rot = Rotation.from_matrix(target_r @ r.T).as_rotvec()
                e = np.concatenate([e, self.length * rot])
            err = float(np.linalg.norm(e))
            if err < tol:
                return q, err, True
            j = self.jacobian(q)[:n_rows]
            if target_r is not None:
                j[3:] *= self.length
            # damped least squares: min |J dq - e|^2 + damping^2 |dq|^2, solved by lstsq
            a = np.vstack([j, damping * np.eye(6)])
            b = np.concatenate([e, np.zeros(6)])
            dq = np.linalg.lstsq(a, b, rcond=None)[0]
            step = float(np.linalg.norm(dq))
            if step > 0.2:  # no leaps: stay on the seed's branch
                dq *= 0.2 / step
            q = np.clip(q + dq, self.lower, self.upper)
        return q, err, err < tol

    def start_configuration(self, target_p, q0=None) -> tuple[np.ndarray, bool]:
        """Joints putting the flange at ``target_p`` (base frame) to start a path.

        From ``q0`` if given, else from the paper's §4 pose turned about joint 1
        towards the point.
        """
        if q0 is None:
            q0 = self.paper_pose.copy()
            p, _ = self.pose(q0)
            turn = math.atan2(target_p[1], target_p[0]) - math.atan2(p[1], p[0])
            # joint 1 nearest to 0, leaving the most travel to either limit
            q0[0] = math.remainder(q0[0] + turn, 2 * math.pi)
        q, _, ok = self.solve(q0, target_p)
        return q, ok


def _quat_matrix(quat) -> np.ndarray:
    """Rotation matrix (3, 3) of a unit quaternion ``(w, x, y, z)`` (MuJoCo's order)."""
    w, x, y, z = (float(v) for v in quat)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def _axis_angle_matrix(axis, angle) -> np.ndarray:
    """Rotation matrices (n, 3, 3) about the unit ``axis`` by each of the ``angle`` (n,) [rad]."""
    ax = np.asarray(axis, dtype=float)
    ax = ax / np.linalg.norm(ax)
    c, s = np.cos(angle)[:, None, None], np.sin(angle)[:, None, None]
    k = np.array([[0.0, -ax[2], ax[1]], [ax[2], 0.0, -ax[0]], [-ax[1], ax[0], 0.0]])
    return c * np.eye(3) + s * k + (1 - c) * np.outer(ax, ax)


@functools.lru_cache(maxsize=1)
def _default_model():
    from sim_backend import lwr

    return lwr.load_lwr_model()


def _default_lwr() -> LwrKinematics:
    """Kinematics on the shared default model with its own MjData (safe across threads)."""
    return LwrKinematics(_default_model())
