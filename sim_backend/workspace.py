"""Cooperative workspace of a HOBM and an LWR, and the singularity margins along a task.

The paper's §3: every payload move the LWR makes must be one the HOBM can follow,
so the cooperative workspace is the intersection of the two machines' workspaces
and must be free of singularities of both (Fig. 8: a radial move through the
stretched-out HOBM cannot be made). This module

* checks a task's payload path against both machines (:func:`check_task`,
  which refuses, and :func:`analyse_task`, which reports margins and flagged
  segments),
* describes the workspaces: the HOBM's annulus ``|l1 - l2| <= r <= l1 + l2``
  about its column within the vertical range ``z_range``, the LWR's reach from
  sampled MuJoCo forward kinematics (:func:`lwr_reach`), their intersection,
  and grids for top (x-y at the task height) and side (r-z) maps
  (:func:`workspace_maps`),
* places the HOBM column to maximise the cooperative area or the smallest
  singularity margin along the path (:func:`optimise_column`; paper Figs. 6-7).

The task
--------
Backends describe the cooperative task as a plain dict (``backend.task(prepared)``)::

    {"hobm": {"base": (x, y), "l1": float, "l2": float,
              "elbow": "left" | "right", "z_range": (zmin, zmax)},
     "lwr": {"base": (x, y, z), "yaw": float, "q0": optional (6,)} or None,
     "path": {"t": ndarray (n,), "xyz": ndarray (n, 3)}}

The path is the payload's grip point, which is the HOBM's link-2 tip (x, y) and
the LWR's ``flange`` site. The LWR model (:func:`sim_backend.lwr.load_lwr_model`)
has its base at its own origin; the task places that origin at ``base`` turned
by ``yaw`` about +z.

Margins
-------
HOBM: ``|sin(phi2)|`` (:func:`sim_backend.kinematics.singularity_margin`), 0 with
the links in line, 1 at a right angle.

LWR: the inverse condition number ``sigma_min / sigma_max`` of the flange's 6x6
Jacobian ``[J_p / L; J_r]`` (MuJoCo ``mj_jacSite``), its translational rows
divided by the characteristic length ``L = |a2| + |a3|`` (1.184 m for Table 2) so
that both halves are rad-like. It is 0 at a singularity (elbow stretched,
wrist axes 4 and 6 parallel, wrist centre on axis 1). The LWR follows the path
holding the flange orientation it has at the start relative to the vertical
plane through its axis and the payload: the flange turns about the vertical
with the payload's azimuth, as joint 1 alone would turn it (the paper's §4
motion, theta1 sweeping with theta2..theta6 fixed, is such a path). The start
configuration is ``lwr["q0"]`` if given, else the position solution nearest to
the paper's §4 pose turned towards the first point.
Along the path each configuration is a damped-least-squares solve seeded from
the previous one, so the LWR cannot jump between configurations mid-path.

Units: m, rad, s throughout.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Any, Literal, Mapping

import numpy as np

from sim_backend.errors import ParameterError, TrajectoryError
from sim_backend import kinematics

#: default smallest allowed HOBM margin |sin(phi2)| [-]
HOBM_MIN_MARGIN = 0.1
#: default smallest allowed LWR inverse condition number [-]. At the paper's §4
#: pose it is 0.156; 0.02 is about 7 deg from the elbow-stretched or the
#: wrist (theta5 = 0) singularity.
LWR_MIN_MARGIN = 0.02
#: default clearance between the HOBM column and the LWR base axis [m]: a UR10
#: base (0.19 m diameter) beside a 0.2 m column with a few cm to spare.
MIN_CLEARANCE = 0.3


# --------------------------------------------------------------------------- task


@dataclass(frozen=True)
class HobmSpec:
    """The HOBM of a task.

    Attributes
    ----------
    base : tuple of 2 float
        Column axis position (x, y) [m].
    l1, l2 : float
        Link lengths [m].
    elbow : {"left", "right"}
        Elbow side (sign of ``phi2``).
    z_range : tuple of 2 float
        Lowest and highest payload height the lift or telescope allows [m].
    """

    base: tuple[float, float]
    l1: float
    l2: float
    elbow: kinematics.Elbow
    z_range: tuple[float, float]

    @property
    def r_min(self) -> float:
        """Inner radius of the annulus ``|l1 - l2|`` [m]."""
        return abs(self.l1 - self.l2)

    @property
    def r_max(self) -> float:
        """Outer radius of the annulus ``l1 + l2`` [m]."""
        return self.l1 + self.l2

    def with_base(self, base) -> "HobmSpec":
        """The same HOBM with its column at ``base`` (x, y) [m]."""
        return HobmSpec((float(base[0]), float(base[1])), self.l1, self.l2, self.elbow, self.z_range)


@dataclass(frozen=True)
class LwrSpec:
    """The LWR of a task: base origin (x, y, z) [m], yaw about +z [rad], optional start joints."""

    base: tuple[float, float, float]
    yaw: float = 0.0
    q0: tuple[float, ...] | None = None

    def to_base(self, xyz) -> np.ndarray:
        """World points (..., 3) [m] expressed in the LWR base frame."""
        p = np.asarray(xyz, dtype=float) - np.asarray(self.base)
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        x = c * p[..., 0] + s * p[..., 1]
        y = -s * p[..., 0] + c * p[..., 1]
        return np.stack([x, y, p[..., 2]], axis=-1)


@dataclass(frozen=True, eq=False)
class CooperativeTask:
    """A parsed cooperative task: the HOBM, the LWR (or None) and the payload path.

    Build it with :meth:`from_dict` from the dict a backend's ``task(prepared)`` returns.
    """

    hobm: HobmSpec
    lwr: LwrSpec | None
    t: np.ndarray
    xyz: np.ndarray

    @classmethod
    def from_dict(cls, task: Mapping[str, Any] | "CooperativeTask") -> "CooperativeTask":
        """Validate a task dict (see the module docstring) and return it parsed.

        Raises
        ------
        ParameterError
            Naming the first key that is missing or has a wrong value.
        """
        if isinstance(task, CooperativeTask):
            return task
        if not isinstance(task, Mapping):
            raise ParameterError(f"a cooperative task must be a dict, got {type(task).__name__}")
        h = _get(task, "hobm", "task")
        if not isinstance(h, Mapping):
            raise ParameterError("task['hobm'] must be a dict")
        l1 = _positive(_get(h, "l1", "task['hobm']"), "task['hobm']['l1']")
        l2 = _positive(_get(h, "l2", "task['hobm']"), "task['hobm']['l2']")
        base = _vector(_get(h, "base", "task['hobm']"), 2, "task['hobm']['base']")
        elbow = h.get("elbow", "left")
        if elbow not in kinematics.ELBOW_SIGN:
            raise ParameterError(f"task['hobm']['elbow'] must be 'left' or 'right', got {elbow!r}")
        zr = _vector(h.get("z_range", (-math.inf, math.inf)), 2, "task['hobm']['z_range']", finite=False)
        if not zr[0] <= zr[1]:
            raise ParameterError(f"task['hobm']['z_range'] must be (zmin, zmax) with zmin <= zmax, got {zr}")
        hobm = HobmSpec(base, l1, l2, elbow, zr)
        lw = task.get("lwr")
        lwr = None
        if lw is not None:
            if not isinstance(lw, Mapping):
                raise ParameterError("task['lwr'] must be a dict or None")
            lbase = _vector(_get(lw, "base", "task['lwr']"), 3, "task['lwr']['base']")
            yaw = float(lw.get("yaw", 0.0))
            q0 = lw.get("q0")
            if q0 is not None:
                q0 = _vector(q0, 6, "task['lwr']['q0']")
            lwr = LwrSpec(lbase, yaw, q0)
        p = _get(task, "path", "task")
        t = np.array(_get(p, "t", "task['path']"), dtype=float).reshape(-1)  # a copy: frozen below
        xyz = np.asarray(_get(p, "xyz", "task['path']"), dtype=float)
        if xyz.ndim != 2 or xyz.shape[1] != 3 or xyz.shape[0] != t.size or t.size == 0:
            raise ParameterError(
                f"task['path'] must hold t of shape (n,) and xyz of shape (n, 3), n >= 1; "
                f"got t {t.shape} and xyz {xyz.shape}"
            )
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(xyz))):
            raise ParameterError("task['path'] holds non-finite times or positions")
        if np.any(np.diff(t) < 0):
            raise ParameterError("task['path']['t'] must not decrease")
        t.setflags(write=False)
        xyz = xyz.copy()
        xyz.setflags(write=False)
        return cls(hobm, lwr, t, xyz)

    @property
    def height(self) -> float:
        """Task height for the top map: the mean payload height along the path [m]."""
        return float(np.mean(self.xyz[:, 2]))

    def with_column(self, base) -> "CooperativeTask":
        """The same task with the HOBM column at ``base`` (x, y) [m]."""
        return CooperativeTask(self.hobm.with_base(base), self.lwr, self.t, self.xyz)


def _get(m: Mapping, key: str, where: str):
    try:
        return m[key]
    except (KeyError, TypeError):
        raise ParameterError(f"{where} has no key {key!r}") from None


def _positive(v, where: str) -> float:
    try:
        v = float(v)
    except (TypeError, ValueError):
        raise ParameterError(f"{where} must be a number > 0 [m], got {v!r}") from None
    if not (v > 0 and math.isfinite(v)):
        raise ParameterError(f"{where} must be a number > 0 [m], got {v!r}")
    return v


def _vector(v, n: int, where: str, finite: bool = True) -> tuple[float, ...]:
    try:
        a = np.asarray(v, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        a = np.array([])
    if a.size != n or (finite and not np.all(np.isfinite(a))) or np.any(np.isnan(a)):
        raise ParameterError(f"{where} must be a list of {n} finite numbers, got {v!r}")
    return tuple(float(x) for x in a)


# --------------------------------------------------------------------------- LWR kinematics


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


@functools.lru_cache(maxsize=1)
def _default_model():
    from sim_backend import lwr

    return lwr.load_lwr_model()


def _default_lwr() -> LwrKinematics:
    """Kinematics on the shared default model with its own MjData (safe across threads)."""
    return LwrKinematics(_default_model())


@dataclass(frozen=True, eq=False)
class LwrReach:
    """The LWR's reachable flange positions as a (rho, z) occupancy grid in its base frame.

    Joint 1 turns the arm about the base's z axis, so the reach is a solid of
    revolution: ``rho`` is the horizontal distance from that axis, ``z`` the
    height above the base. Built by :func:`lwr_reach` from sampled forward kinematics.

    Attributes
    ----------
    rho_edges, z_edges : ndarray
        Cell edges [m].
    mask : ndarray of bool, shape (len(z_edges) - 1, len(rho_edges) - 1)
        Reachable cells.
    max_reach : float
        Largest distance of the flange from the shoulder (the origin of DH frame 1,
        on joint 2's axis) found by sampling and refined by a local optimiser [m].
    min_rho : float
        Smallest horizontal distance of the flange from joint 1's axis, same method [m].
    shoulder_z : float
        Height of the shoulder above the base [m].
    """

    rho_edges: np.ndarray
    z_edges: np.ndarray
    mask: np.ndarray
    max_reach: float
    min_rho: float
    shoulder_z: float

    def contains(self, rho, z) -> np.ndarray:
        """Whether base-frame points at horizontal distance ``rho`` and height ``z`` are reachable."""
        rho = np.asarray(rho, dtype=float)
        z = np.asarray(z, dtype=float)
        i = np.searchsorted(self.z_edges, z, side="right") - 1
        k = np.searchsorted(self.rho_edges, rho, side="right") - 1
        ok = (i >= 0) & (i < self.mask.shape[0]) & (k >= 0) & (k < self.mask.shape[1])
        out = np.zeros(np.broadcast(rho, z).shape, dtype=bool)
        out[ok] = self.mask[i[ok], k[ok]]
        return out

    def area_at(self, z: float) -> float:
        """Area of the horizontal slice of the reach at base-frame height ``z`` [m^2]."""
        i = np.searchsorted(self.z_edges, z, side="right") - 1
        if not 0 <= i < self.mask.shape[0]:
            return 0.0
        r = self.rho_edges
        return float(np.sum(np.pi * (r[1:] ** 2 - r[:-1] ** 2)[self.mask[i]]))


@functools.lru_cache(maxsize=4)
def lwr_reach(n_samples: int = 2**16, cell: float = 0.02, seed: int = 0) -> LwrReach:
    """The reach of the default LWR model from sampled MuJoCo forward kinematics.

    Joints 2-5 are drawn from a scrambled Sobol sequence within their limits
    (at most one turn: they are periodic); joints 1 and 6 do not change the
    flange origin's distance from joint 1's axis nor its height. Every cell of a
    ``cell``-sized (rho, z) grid holding a sample is reachable; a morphological
    closing fills cells the samples skipped. The largest distance from the
    shoulder and the smallest distance from joint 1's axis are then refined from
    the best samples with ``scipy.optimize.minimize``.

    Parameters
    ----------
    n_samples : int
        Number of joint samples (a power of 2 keeps the Sobol sequence balanced).
    cell : float
        Grid cell size [m].
    seed : int
        Seed of the Sobol scrambling.

    Raises
    ------
    ParameterError
        If joint 1 cannot turn a full circle (the reach would not be a solid of revolution).
    """
    from scipy import ndimage, optimize
    from scipy.stats import qmc

    kin = _default_lwr()
    if kin.upper[0] - kin.lower[0] < 2 * np.pi - 1e-9:
        raise ParameterError("the LWR reach map needs joint1 to turn a full circle")
    lo = np.maximum(kin.lower[1:5], -np.pi)
    hi = np.minimum(kin.upper[1:5], np.pi)
    u = qmc.Sobol(4, seed=seed).random(n_samples)
    q = np.zeros((n_samples, 6))
    q[:, 1:5] = lo + u * (hi - lo)
    pts = np.empty((n_samples, 3))
    for i in range(n_samples):
        pts[i] = kin.pose(q[i])[0]
    shoulder_z, _ = _shoulder(kin)
    rho = np.hypot(pts[:, 0], pts[:, 1])
    z = pts[:, 2]

    def dist(qq):  # negative distance of the flange from the shoulder
        p = kin.pose(qq)[0]
        return -math.sqrt(p[0] ** 2 + p[1] ** 2 + (p[2] - shoulder_z) ** 2)

    def horiz(qq):
        p = kin.pose(qq)[0]
        return math.hypot(p[0], p[1])

    bounds = list(zip(kin.lower, kin.upper))
    dsq = rho**2 + (z - shoulder_z) ** 2
    best_far = q[np.argsort(-dsq)[:5]]
    best_near = q[np.argsort(rho)[:5]]
    max_reach = max(-optimize.minimize(dist, x, bounds=bounds, method="L-BFGS-B").fun for x in best_far)
    min_rho = min(optimize.minimize(horiz, x, bounds=bounds, method="L-BFGS-B").fun for x in best_near)
    max_reach = max(max_reach, float(np.sqrt(dsq.max())))
    min_rho = min(min_rho, float(rho.min()))

    top = max_reach + cell
    rho_edges = np.arange(0.0, top + cell, cell)
    z_edges = np.arange(shoulder_z - top, shoulder_z + top + cell, cell)
    hist, _, _ = np.histogram2d(z, rho, bins=(z_edges, rho_edges))
    mask = ndimage.binary_closing(hist > 0, structure=np.ones((3, 3)), iterations=2, border_value=0)
    mask |= hist > 0
    for arr in (rho_edges, z_edges, mask):
        arr.setflags(write=False)
    return LwrReach(rho_edges, z_edges, mask, float(max_reach), float(min_rho), float(shoulder_z))


def _shoulder(kin: LwrKinematics) -> tuple[float, np.ndarray]:
    """Height of the shoulder (origin of DH frame 1, body ``link1``) and that origin in the base frame."""
    kin.pose(np.zeros(6))
    b = kin._mj.mj_name2id(kin.model, kin._mj.mjtObj.mjOBJ_BODY, "link1")
    o = kin.data.xpos[b].copy()
    return float(o[2]), o


# --------------------------------------------------------------------------- margins


@dataclass(frozen=True)
class Segment:
    """A stretch of the path under a threshold or outside a workspace.

    Attributes
    ----------
    machine : {"HOBM", "LWR"}
    kind : {"outside", "singular"}
        Outside the machine's workspace, or inside with its margin below the threshold.
    t_start, t_end : float
        First and last time of the stretch [s].
    worst : float
        Smallest margin on the stretch [-] (NaN when wholly outside).
    """

    machine: str
    kind: str
    t_start: float
    t_end: float
    worst: float


@dataclass(frozen=True, eq=False)
class TaskMargins:
    """Singularity margins of both machines along a task's path.

    Attributes
    ----------
    hobm_min : float
        Smallest HOBM margin ``|sin(phi2)|`` on the path points inside its workspace [-]
        (NaN if none is).
    hobm_min_time : float
        Time of that point [s].
    hobm_min_xyz : tuple of 3 float
        Position of that point [m].
    lwr_min, lwr_min_time, lwr_min_xyz
        The same for the LWR's inverse condition number; None without an LWR.
    segments : tuple of Segment
        Stretches outside a workspace or under a threshold, in time order.
    hobm_threshold, lwr_threshold : float
        The thresholds used [-].
    t, xyz : ndarray of shape (n,), (n, 3)
        The path [s], [m].
    hobm_margin : ndarray of shape (n,)
        ``|sin(phi2)|`` at each point (NaN outside the annulus).
    hobm_inside : ndarray of bool, shape (n,)
        Inside the annulus and the vertical range.
    phi : ndarray of shape (n, 2)
        HOBM joint angles [rad] (NaN outside).
    lwr_margin, lwr_reached : ndarray of shape (n,) or None
        LWR margin (NaN where not reached) and whether the point was reached.
    lwr_q : ndarray of shape (n, 6) or None
        LWR joints along the path [rad].
    lwr_error : ndarray of shape (n,) or None
        Remaining inverse-kinematics error [m] (position plus L times orientation).
    """

    hobm_min: float
    hobm_min_time: float
    hobm_min_xyz: tuple[float, float, float]
    lwr_min: float | None
    lwr_min_time: float | None
    lwr_min_xyz: tuple[float, float, float] | None
    segments: tuple[Segment, ...]
    hobm_threshold: float
    lwr_threshold: float
    t: np.ndarray = field(repr=False)
    xyz: np.ndarray = field(repr=False)
    hobm_margin: np.ndarray = field(repr=False)
    hobm_inside: np.ndarray = field(repr=False)
    phi: np.ndarray = field(repr=False)
    lwr_margin: np.ndarray | None = field(repr=False, default=None)
    lwr_reached: np.ndarray | None = field(repr=False, default=None)
    lwr_q: np.ndarray | None = field(repr=False, default=None)
    lwr_error: np.ndarray | None = field(repr=False, default=None)

    @property
    def ok(self) -> bool:
        """Whether no stretch of the path was flagged."""
        return not self.segments


def analyse_task(
    task,
    *,
    hobm_min_margin: float = HOBM_MIN_MARGIN,
    lwr_min_margin: float = LWR_MIN_MARGIN,
    lwr_max_points: int = 400,
) -> TaskMargins:
    """Margins of the HOBM and the LWR along a task's path, without raising on bad paths.

    Parameters
    ----------
    task : dict or CooperativeTask
        The cooperative task (module docstring).
    hobm_min_margin : float
        Threshold on ``|sin(phi2)|`` below which a stretch is flagged [-].
    lwr_min_margin : float
        Threshold on the LWR's inverse condition number [-].
    lwr_max_points : int
        At most this many distinct path points are solved for the LWR, evenly
        spread in index (always the first and last); margins in between are
        interpolated, and the IK seed steps from one solved point to the next.

    Returns
    -------
    TaskMargins

    Raises
    ------
    ParameterError
        If the task dict is malformed.
    """
    task = CooperativeTask.from_dict(task)
    h = task.hobm
    t, xyz = task.t, task.xyz
    phi1, phi2 = kinematics.inverse(xyz[:, :2], h.l1, h.l2, h.base, h.elbow)
    in_z = (xyz[:, 2] >= h.z_range[0]) & (xyz[:, 2] <= h.z_range[1])
    in_plane = np.isfinite(phi2)
    margin = np.where(in_plane, kinematics.singularity_margin(np.where(in_plane, phi2, 0.0)), np.nan)
    inside = in_plane & in_z
    segments = _segments("HOBM", t, margin, inside, hobm_min_margin)
    hmin, htime, hxyz = _minimum(margin, inside, t, xyz)

    lwr_fields: dict[str, Any] = {}
    lmin = ltime = lxyz = None
    if task.lwr is not None:
        q, lm, reached, err = _lwr_along(task, lwr_max_points)
        segments += _segments("LWR", t, lm, reached, lwr_min_margin)
        lmin, ltime, lxyz = _minimum(lm, reached, t, xyz)
        lwr_fields = dict(lwr_margin=lm, lwr_reached=reached, lwr_q=q, lwr_error=err)
    segments.sort(key=lambda s: (s.t_start, s.machine))
    phi = np.stack([np.unwrap(np.where(in_plane, phi1, 0.0)), np.unwrap(np.where(in_plane, phi2, 0.0))], axis=1)
    phi[~in_plane] = np.nan
    return TaskMargins(
        hobm_min=hmin, hobm_min_time=htime, hobm_min_xyz=hxyz,
        lwr_min=lmin, lwr_min_time=ltime, lwr_min_xyz=lxyz,
        segments=tuple(segments), hobm_threshold=float(hobm_min_margin), lwr_threshold=float(lwr_min_margin),
        t=t, xyz=xyz, hobm_margin=margin, hobm_inside=inside, phi=phi, **lwr_fields,
    )


def check_task(
    task,
    *,
    hobm_min_margin: float = HOBM_MIN_MARGIN,
    lwr_min_margin: float = LWR_MIN_MARGIN,
    lwr_max_points: int = 400,
) -> TaskMargins:
    """Refuse a task whose path either machine cannot follow; return its margins otherwise.

    The first problem in time is reported: the path leaving the HOBM's annulus
    or vertical range, ``|sin(phi2)| < hobm_min_margin``, the path leaving the
    LWR's reach (no joint solution continuing from the previous point), or the
    LWR's inverse condition number ``< lwr_min_margin``.

    Parameters
    ----------
    task, hobm_min_margin, lwr_min_margin, lwr_max_points
        As for :func:`analyse_task`.

    Returns
    -------
    TaskMargins
        With no flagged segments.

    Raises
    ------
    TrajectoryError
        One line naming the machine, the time [s] and the position [m].
    ParameterError
        If the task dict is malformed.
    """
    task = CooperativeTask.from_dict(task)
    m = analyse_task(task, hobm_min_margin=hobm_min_margin, lwr_min_margin=lwr_min_margin,
                     lwr_max_points=lwr_max_points)
    if m.ok:
        return m
    h, t, xyz = task.hobm, m.t, m.xyz
    first = m.segments[0]
    i = int(np.searchsorted(t, first.t_start))
    # several points may share t_start (a dwell): take the first flagged one
    if first.machine == "HOBM":
        z_out = not (h.z_range[0] <= xyz[i, 2] <= h.z_range[1])
        if np.isfinite(m.hobm_margin[i]) and z_out:
            raise TrajectoryError(
                f"payload path leaves the HOBM's vertical range at t = {t[i]:.3f} s, position "
                f"{_fmt(xyz[i])} m: height {xyz[i, 2]:.3f} m, the lift reaches "
                f"{h.z_range[0]:.3f} to {h.z_range[1]:.3f} m"
            )
        # the shared planar check words the HOBM's own problems; give it the path up to here
        kinematics.check_path(xyz[: i + 1], t[: i + 1], h.l1, h.l2, h.base, h.elbow,
                              min_margin=hobm_min_margin, what="payload path")
        raise AssertionError("unreachable: check_path accepted a flagged point")  # pragma: no cover
    if first.kind == "outside":
        why = ("no joint solution puts the flange there" if i == 0 else
               "no joint solution continues from the previous point with the flange orientation held")
        raise TrajectoryError(
            f"payload path leaves the LWR's reach at t = {t[i]:.3f} s, position {_fmt(xyz[i])} m: "
            f"{why} (remaining error {m.lwr_error[i]:.3g} m); move the path or the LWR base"
        )
    raise TrajectoryError(
        f"payload path comes near an LWR singularity at t = {t[i]:.3f} s, position {_fmt(xyz[i])} m: "
        f"inverse condition number of the flange Jacobian {m.lwr_margin[i]:.3f} < {lwr_min_margin:g}; "
        f"move the path or the LWR base"
    )


def _lwr_along(task: CooperativeTask, max_points: int):
    """Follow the path with the LWR: joints, margins, reached flags and IK errors at every point."""
    kin = _default_lwr()
    n = task.t.size
    pb = task.lwr.to_base(task.xyz)
    # solve only where the point moves (dwell phases repeat one point), at most max_points
    distinct = np.concatenate([[0], np.flatnonzero(np.any(np.diff(pb, axis=0) != 0, axis=1)) + 1])
    if distinct.size > max_points:
        pick = np.unique(np.round(np.linspace(0, distinct.size - 1, max_points)).astype(int))
        distinct = distinct[pick]
    q_all = np.full((n, 6), np.nan)
    lm = np.full(n, np.nan)
    err = np.full(n, np.nan)
    reached_s = np.zeros(distinct.size, dtype=bool)
    q_s = np.full((distinct.size, 6), np.nan)
    m_s = np.full(distinct.size, np.nan)
    e_s = np.full(distinct.size, np.nan)
    q, ok = kin.start_configuration(pb[0], task.lwr.q0)
    r_start = kin.pose(q)[1] if ok else None
    # the flange keeps its orientation relative to the vertical plane through the LWR's
    # axis and the payload: it turns about z with the payload's azimuth, as joint 1 alone
    # would turn it (the paper's §4 motion is exactly such a turn)
    azimuth = np.unwrap(np.arctan2(pb[distinct, 1], pb[distinct, 0]))
    for k, i in enumerate(distinct):
        if not ok:
            e_s[k:] = np.linalg.norm(kin.pose(q)[0] - pb[i]) if k == 0 else np.inf
            break
        q, e, ok = kin.solve(q, pb[i], _rz(azimuth[k] - azimuth[0]) @ r_start)
        e_s[k] = e
        if not ok:
            break
        reached_s[k] = True
        q_s[k] = q
        m_s[k] = kin.margin(q)
    # spread the solved points over all points: each point takes the last solved point at
    # or before it; a point after the last reached one is unreached
    owner = np.searchsorted(distinct, np.arange(n), side="right") - 1
    reached = reached_s[owner]
    idx = np.arange(n)
    good = np.flatnonzero(reached_s)
    if good.size:
        lm = np.interp(idx, distinct[good], m_s[good])
        for j in range(6):
            q_all[:, j] = np.interp(idx, distinct[good], q_s[good, j])
    # an unreached solved point makes every point from the previous solved point on unreached
    if not reached_s.all():
        k_bad = int(np.argmin(reached_s))
        start = distinct[k_bad - 1] + 1 if k_bad > 0 else 0
        reached[start:] = False
    lm = np.where(reached, lm, np.nan)
    q_all[~reached] = np.nan
    err = e_s[owner]
    return q_all, lm, reached, err


def _rz(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _segments(machine: str, t, margin, inside, threshold) -> list[Segment]:
    out: list[Segment] = []
    for kind, bad in (("outside", ~inside), ("singular", inside & (margin < threshold))):
        for a, b in _runs(bad):
            worst = float(np.nanmin(margin[a:b])) if np.any(np.isfinite(margin[a:b])) else math.nan
            out.append(Segment(machine, kind, float(t[a]), float(t[b - 1]), worst))
    return out


def _runs(mask) -> list[tuple[int, int]]:
    """Half-open index ranges [a, b) where ``mask`` is True."""
    m = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]])
    d = np.flatnonzero(np.diff(m.astype(int)))
    return list(zip(d[0::2].tolist(), d[1::2].tolist()))


def _minimum(margin, valid, t, xyz):
    if not np.any(valid):
        return math.nan, math.nan, (math.nan,) * 3
    i = int(np.nanargmin(np.where(valid, margin, np.inf)))
    return float(margin[i]), float(t[i]), tuple(float(v) for v in xyz[i])


def _fmt(p) -> str:
    return "[" + ", ".join(f"{v:.3f}" for v in p) + "]"


# --------------------------------------------------------------------------- areas and maps


@dataclass(frozen=True)
class AreaEstimate:
    """An area found by sampling: value [m^2], its binomial standard error [m^2] and the sample count.

    The samples are a scrambled Sobol sequence, whose error is usually well
    below the binomial (Monte Carlo) standard error quoted.
    """

    value: float
    stderr: float
    n: int


def _sobol_box(lo, hi, n: int, seed: int) -> np.ndarray:
    from scipy.stats import qmc

    u = qmc.Sobol(2, seed=seed).random(n)
    return np.asarray(lo) + u * (np.asarray(hi) - np.asarray(lo))


def _hobm_usable(hobm: HobmSpec, xy, min_margin: float) -> np.ndarray:
    """Points (..., 2) inside the HOBM annulus with ``|sin(phi2)| >= min_margin``."""
    _, phi2 = kinematics.inverse(xy, hobm.l1, hobm.l2, hobm.base, hobm.elbow)
    ok = np.isfinite(phi2)
    if min_margin > 0:
        ok &= kinematics.singularity_margin(np.where(ok, phi2, 0.0)) >= min_margin
    return ok


def _estimate(inside, box_area: float) -> AreaEstimate:
    p = float(np.mean(inside))
    n = inside.size
    return AreaEstimate(float(box_area * p), float(box_area * math.sqrt(max(p * (1 - p), 0.0) / n)), int(n))


def hobm_workspace_area(task_or_hobm, *, min_margin: float = 0.0, n: int = 2**14,
                        seed: int = 0) -> AreaEstimate:
    """Horizontal area of the HOBM's workspace by sampling [m^2].

    A point belongs to the workspace when :func:`sim_backend.kinematics.inverse`
    finds joint angles for it (and, with ``min_margin > 0``, ``|sin(phi2)| >=
    min_margin``). The points are ``n`` Sobol samples of the square of side
    ``2 (l1 + l2)`` about the column. Without a margin the area is
    ``pi ((l1 + l2)^2 - (l1 - l2)^2)``.
    """
    hobm = task_or_hobm if isinstance(task_or_hobm, HobmSpec) else CooperativeTask.from_dict(task_or_hobm).hobm
    c = np.asarray(hobm.base)
    pts = _sobol_box(c - hobm.r_max, c + hobm.r_max, n, seed)
    return _estimate(_hobm_usable(hobm, pts, min_margin), (2 * hobm.r_max) ** 2)


def _lwr_slice_points(lwr: LwrSpec, z: float, n: int, seed: int):
    """Sobol points of the LWR's reach box at world height ``z``, their reach flags and the box area."""
    reach = lwr_reach()
    zb = z - lwr.base[2]
    r = reach.rho_edges[-1]
    pts = _sobol_box((lwr.base[0] - r, lwr.base[1] - r), (lwr.base[0] + r, lwr.base[1] + r), n, seed)
    rho = np.hypot(pts[:, 0] - lwr.base[0], pts[:, 1] - lwr.base[1])
    return pts, reach.contains(rho, np.full(rho.shape, zb)), (2 * r) ** 2


def cooperative_area(task, *, z: float | None = None, min_margin: float = 0.0, n: int = 2**14,
                     seed: int = 0) -> AreaEstimate:
    """Horizontal area of the cooperative workspace at height ``z`` by sampling [m^2].

    Points reachable by the LWR (:func:`lwr_reach`) and inside the HOBM's
    annulus with ``|sin(phi2)| >= min_margin``; none if ``z`` is outside the
    HOBM's vertical range. Without an LWR this is the HOBM's own area.

    Parameters
    ----------
    z : float, optional
        World height [m]; default the task height (mean path height).
    """
    task = CooperativeTask.from_dict(task)
    z = task.height if z is None else float(z)
    if not task.hobm.z_range[0] <= z <= task.hobm.z_range[1]:
        return AreaEstimate(0.0, 0.0, n)
    if task.lwr is None:
        return hobm_workspace_area(task.hobm, min_margin=min_margin, n=n, seed=seed)
    pts, in_lwr, box = _lwr_slice_points(task.lwr, z, n, seed)
    return _estimate(in_lwr & _hobm_usable(task.hobm, pts, min_margin), box)


@dataclass(frozen=True, eq=False)
class WorkspaceMaps:
    """Gridded top (x-y at the task height) and side (s-z) views of the cooperative workspace.

    The side view is the vertical section through the HOBM column along the unit
    vector ``side_dir`` (towards the LWR base, or the path's start without an
    LWR): ``s`` is the signed distance from the column, so the HOBM's radius is
    ``|s|`` and, the section passing through the LWR's axis, the LWR's is
    ``|s - d|``.

    Attributes
    ----------
    task : CooperativeTask
    z : float
        Height of the top view [m].
    x, y : ndarray
        Cell centres of the top view [m].
    top_margin : ndarray of shape (len(y), len(x))
        HOBM ``|sin(phi2)|`` (NaN outside its workspace at height ``z``).
    top_lwr : ndarray of bool or None
        LWR reach at height ``z``.
    top_coop : ndarray of bool
        Cooperative workspace (HOBM and LWR; the HOBM's alone without an LWR).
    s, zs : ndarray
        Cell centres of the side view [m].
    side_margin, side_lwr, side_coop : ndarray of shape (len(zs), len(s))
        As for the top view.
    side_dir : tuple of 2 float
        Direction of ``s`` in the world's x-y plane.
    lwr_offset : float or None
        ``d``: horizontal distance from the column to the LWR base [m].
    hobm_area, lwr_area, coop_area, usable_area : float
        Areas in the top view [m^2]: the HOBM's annulus, the LWR's slice, their
        intersection and the part of it with ``|sin(phi2)| >= hobm_threshold``.
    hobm_threshold : float
    cell : float
        Grid cell size [m].
    """

    task: CooperativeTask
    z: float
    x: np.ndarray
    y: np.ndarray
    top_margin: np.ndarray
    top_lwr: np.ndarray | None
    top_coop: np.ndarray
    s: np.ndarray
    zs: np.ndarray
    side_margin: np.ndarray
    side_lwr: np.ndarray | None
    side_coop: np.ndarray
    side_dir: tuple[float, float]
    lwr_offset: float | None
    hobm_area: float
    lwr_area: float | None
    coop_area: float
    usable_area: float
    hobm_threshold: float
    cell: float


def _margin_of_radius(hobm: HobmSpec, r) -> np.ndarray:
    """``|sin(phi2)|`` of the HOBM at distance ``r`` from its column (NaN outside the annulus)."""
    r = np.asarray(r, dtype=float)
    c2 = (r * r - hobm.l1**2 - hobm.l2**2) / (2 * hobm.l1 * hobm.l2)
    return np.where(np.abs(c2) <= 1.0, np.sqrt(np.clip(1.0 - c2 * c2, 0.0, 1.0)), np.nan)


def workspace_maps(task, *, z: float | None = None, hobm_min_margin: float = HOBM_MIN_MARGIN,
                   cell: float = 0.02) -> WorkspaceMaps:
    """Grids of the HOBM margin, the LWR reach and the cooperative workspace for the maps.

    Parameters
    ----------
    task : dict or CooperativeTask
    z : float, optional
        Height of the top view [m]; default the task height (mean path height).
    hobm_min_margin : float
        Threshold of the "usable" cooperative area [-].
    cell : float
        Grid cell size [m].
    """
    task = CooperativeTask.from_dict(task)
    h, lw = task.hobm, task.lwr
    z = task.height if z is None else float(z)
    c = np.asarray(h.base)
    reach = lwr_reach() if lw is not None else None
    lo, hi = c - h.r_max, c + h.r_max
    if lw is not None:
        rl = reach.rho_edges[-1]
        lo = np.minimum(lo, np.asarray(lw.base[:2]) - rl)
        hi = np.maximum(hi, np.asarray(lw.base[:2]) + rl)
    x = np.arange(lo[0] + cell / 2, hi[0], cell)
    y = np.arange(lo[1] + cell / 2, hi[1], cell)
    gx, gy = np.meshgrid(x, y)
    in_z = h.z_range[0] <= z <= h.z_range[1]
    top_margin = _margin_of_radius(h, np.hypot(gx - c[0], gy - c[1]))
    if not in_z:
        top_margin[:] = np.nan
    hobm_in = np.isfinite(top_margin)
    top_lwr = None
    if lw is not None:
        top_lwr = reach.contains(np.hypot(gx - lw.base[0], gy - lw.base[1]), np.full(gx.shape, z - lw.base[2]))
        top_coop = hobm_in & top_lwr
    else:
        top_coop = hobm_in
    ca = cell * cell
    usable = top_coop & (np.nan_to_num(top_margin) >= hobm_min_margin)

    # side view: the section through the column towards the LWR (or the path's start)
    if lw is not None and math.hypot(lw.base[0] - c[0], lw.base[1] - c[1]) > 1e-9:
        e = np.array(lw.base[:2]) - c
    else:
        e = task.xyz[0, :2] - c
    e = e / np.linalg.norm(e) if np.linalg.norm(e) > 1e-9 else np.array([1.0, 0.0])
    d = float(np.dot(np.array(lw.base[:2]) - c, e)) if lw is not None else None
    s_lo, s_hi = -h.r_max, h.r_max
    zr = [h.z_range[0], h.z_range[1]]
    pz = task.xyz[:, 2]
    z_lo = zr[0] if math.isfinite(zr[0]) else float(pz.min()) - 1.0
    z_hi = zr[1] if math.isfinite(zr[1]) else float(pz.max()) + 1.0
    if lw is not None:
        rl = reach.rho_edges[-1]
        s_lo, s_hi = min(s_lo, d - rl), max(s_hi, d + rl)
        z_lo = min(z_lo, lw.base[2] + reach.z_edges[0])
        z_hi = max(z_hi, lw.base[2] + reach.z_edges[-1])
    z_lo, z_hi = min(z_lo, float(pz.min())), max(z_hi, float(pz.max()))
    s = np.arange(s_lo + cell / 2, s_hi, cell)
    zs = np.arange(z_lo + cell / 2, z_hi, cell)
    gs, gz = np.meshgrid(s, zs)
    side_margin = _margin_of_radius(h, np.abs(gs))
    side_margin[(gz < h.z_range[0]) | (gz > h.z_range[1])] = np.nan
    side_lwr = None
    side_coop = np.isfinite(side_margin)
    if lw is not None:
        side_lwr = reach.contains(np.abs(gs - d), gz - lw.base[2])
        side_coop = side_coop & side_lwr
    return WorkspaceMaps(
        task=task, z=z, x=x, y=y, top_margin=top_margin, top_lwr=top_lwr, top_coop=top_coop,
        s=s, zs=zs, side_margin=side_margin, side_lwr=side_lwr, side_coop=side_coop,
        side_dir=(float(e[0]), float(e[1])), lwr_offset=d,
        hobm_area=float(hobm_in.sum() * ca), lwr_area=None if top_lwr is None else float(top_lwr.sum() * ca),
        coop_area=float(top_coop.sum() * ca), usable_area=float(usable.sum() * ca),
        hobm_threshold=float(hobm_min_margin), cell=float(cell),
    )


# --------------------------------------------------------------------------- column placement


@dataclass(frozen=True)
class ColumnPlacement:
    """Where to put the HOBM column, and what it gains over the naive placement.

    Attributes
    ----------
    objective : {"margin", "area"}
        ``"margin"``: the smallest ``|sin(phi2)|`` along the path (negative: the
        largest distance [m] by which a point leaves the annulus).
        ``"area"``: the usable cooperative area at the task height, where
        ``|sin(phi2)| >= hobm_min_margin`` [m^2].
    unit : str
    naive_base : tuple of 2 float
        The naive placement: the task's column as given [m].
    naive_value, best_value : float
        The objective there and at the best placement.
    best_base : tuple of 2 float
        The best column position found [m].
    gain : float
        ``best_value - naive_value`` (>= 0: the naive placement is a candidate).
    min_clearance : float
        Smallest allowed distance from the column to the LWR base [m].
    evaluations : int
        Objective evaluations spent.
    success : bool
        Whether the best placement is feasible (clearance kept; for ``"margin"``
        the whole path inside the annulus).
    """

    objective: str
    unit: str
    naive_base: tuple[float, float]
    naive_value: float
    best_base: tuple[float, float]
    best_value: float
    gain: float
    min_clearance: float
    evaluations: int
    success: bool


def optimise_column(
    task,
    *,
    objective: Literal["margin", "area"] = "margin",
    hobm_min_margin: float = HOBM_MIN_MARGIN,
    min_clearance: float = MIN_CLEARANCE,
    bounds: tuple[tuple[float, float], tuple[float, float]] | None = None,
    seed: int = 0,
    maxiter: int = 80,
    n_area: int = 2**12,
) -> ColumnPlacement:
    """Place the HOBM column (x, y) by differential evolution (paper Figs. 6-7).

    Only the column moves; the links, the elbow side, the LWR and the path stay.
    The column keeps at least ``min_clearance`` from the LWR base axis.

    Parameters
    ----------
    task : dict or CooperativeTask
    objective : {"margin", "area"}
        See :class:`ColumnPlacement`. ``"area"`` needs an LWR.
    hobm_min_margin : float
        Threshold of the usable area (objective ``"area"``) [-].
    min_clearance : float
        [m].
    bounds : ((xmin, xmax), (ymin, ymax)), optional
        Search box [m]; default the path's horizontal bounding box grown by
        ``l1 + l2``, and always holding the naive placement.
    seed : int
        Seed of the optimiser (and of the area samples).
    maxiter : int
        Differential-evolution generations.
    n_area : int
        Sobol samples of the LWR's slice for the area objective (fixed for all
        candidates, so the objective is deterministic).

    Raises
    ------
    ParameterError
        For an unknown objective, or ``"area"`` without an LWR.
    """
    from scipy import optimize

    task = CooperativeTask.from_dict(task)
    h, lw = task.hobm, task.lwr
    naive = np.asarray(h.base, dtype=float)
    if objective == "margin":
        xy = np.unique(task.xyz[:, :2], axis=0)
        unit = "-"

        def value(cxy):
            r = np.hypot(xy[:, 0] - cxy[0], xy[:, 1] - cxy[1])
            out = np.maximum(h.r_min - r, r - h.r_max)  # > 0 outside the annulus
            if np.any(out > 0):
                return -float(out.max())
            return float(np.nanmin(_margin_of_radius(h, r)))

    elif objective == "area":
        if lw is None:
            raise ParameterError("the 'area' column objective needs a task with an LWR")
        unit = "m^2"
        z = task.height
        pts, in_lwr, box = _lwr_slice_points(lw, z, n_area, seed)
        pts = pts[in_lwr]
        in_z = h.z_range[0] <= z <= h.z_range[1]

        def value(cxy):
            if not in_z:
                return 0.0
            return box * float(np.count_nonzero(_hobm_usable(h.with_base(cxy), pts, hobm_min_margin))) / n_area

    else:
        raise ParameterError(f"column objective must be 'margin' or 'area', got {objective!r}")

    def clearance_gap(cxy) -> float:
        if lw is None:
            return 0.0
        return max(0.0, min_clearance - math.hypot(cxy[0] - lw.base[0], cxy[1] - lw.base[1]))

    def cost(cxy):
        gap = clearance_gap(cxy)
        if gap > 0:  # infeasible: worse than any feasible placement, graded towards feasibility
            return 1e3 + gap
        return -value(cxy)

    if bounds is None:
        p = task.xyz[:, :2]
        bounds = tuple((float(min(p[:, k].min() - h.r_max, naive[k] - 0.1)),
                        float(max(p[:, k].max() + h.r_max, naive[k] + 0.1))) for k in range(2))
    else:
        bounds = tuple((float(min(b[0], naive[k])), float(max(b[1], naive[k]))) for k, b in enumerate(bounds))
    res = optimize.differential_evolution(
        cost, bounds, seed=seed, maxiter=maxiter, popsize=15, tol=1e-8, x0=naive,
        polish=objective == "margin", updating="immediate",
    )
    naive_cost = cost(naive)
    best = np.asarray(res.x, dtype=float)
    if res.fun > naive_cost:  # never report a placement worse than the naive one
        best = naive
    best_cost = min(float(res.fun), naive_cost)
    feasible = best_cost < 1e3 and (objective != "margin" or -best_cost >= 0)
    naive_value = value(naive) if naive_cost < 1e3 else math.nan
    best_value = value(best)
    if best_value <= naive_value:  # a plateau: do not suggest a move that gains nothing
        best, best_value = naive, naive_value
    gain = best_value - naive_value if math.isfinite(naive_value) else math.nan
    return ColumnPlacement(
        objective=objective, unit=unit, naive_base=(float(naive[0]), float(naive[1])),
        naive_value=float(naive_value), best_base=(float(best[0]), float(best[1])),
        best_value=float(best_value), gain=float(gain), min_clearance=float(min_clearance),
        evaluations=int(res.nfev) + 1, success=bool(feasible),
    )


# --------------------------------------------------------------------------- whole analysis
@dataclass(frozen=True, eq=False)
class WorkspaceAnalysis:
    """Everything ``doe run`` and ``doe workspace`` show of a cooperative task.

    Attributes
    ----------
    task : CooperativeTask
    margins : TaskMargins
        Margins of both machines along the path and the flagged segments.
    maps : WorkspaceMaps
        Gridded top and side maps (drawn by ``doe.report.fig_workspace``).
    placement : ColumnPlacement
        The best HOBM column placement for ``placement.objective``.
    hobm_threshold, lwr_threshold : float
        Smallest allowed HOBM ``|sin(phi2)|`` and LWR inverse condition number [-].
    """

    task: CooperativeTask
    margins: TaskMargins
    maps: WorkspaceMaps
    placement: ColumnPlacement
    hobm_threshold: float
    lwr_threshold: float

    def summary(self) -> dict[str, Any]:
        """The content of ``workspace.json`` (docs/outputs.md): plain floats, None for NaN."""
        margins, maps, placement = self.margins, self.maps, self.placement

        def num(x):
            return None if x is None or x != x else float(x)

        return {
            "hobm_min_margin": num(margins.hobm_min),
            "hobm_min_time": num(margins.hobm_min_time),
            "hobm_min_xyz": [float(v) for v in margins.hobm_min_xyz],
            "hobm_threshold": self.hobm_threshold,
            "lwr_min_margin": num(margins.lwr_min),
            "lwr_min_time": num(margins.lwr_min_time),
            "lwr_min_xyz": None if margins.lwr_min_xyz is None else [float(v) for v in margins.lwr_min_xyz],
            "lwr_threshold": self.lwr_threshold,
            "segments": [
                {"machine": g.machine, "kind": g.kind, "t_start": float(g.t_start), "t_end": float(g.t_end),
                 "worst": num(g.worst)} for g in margins.segments
            ],
            "z": float(maps.z),
            "cooperative_area": num(maps.coop_area),
            "usable_area": num(maps.usable_area),
            "hobm_area": num(maps.hobm_area),
            "lwr_area": num(maps.lwr_area),
            "placement": {
                "objective": placement.objective, "unit": placement.unit,
                "naive_base": [float(v) for v in placement.naive_base], "naive_value": num(placement.naive_value),
                "best_base": [float(v) for v in placement.best_base], "best_value": num(placement.best_value),
                "gain": num(placement.gain), "success": bool(placement.success),
            },
        }


def analyse_workspace(task, *, hobm_min_margin: float | None = None, lwr_min_margin: float | None = None,
                      objective: str = "margin", seed: int = 0) -> WorkspaceAnalysis:
    """Margins along the path, the maps and the best column placement of a cooperative task.

    The one computation behind ``workspace/workspace.json`` and the maps, shared
    by ``doe run`` and ``doe workspace``.

    Parameters
    ----------
    task : dict or CooperativeTask
        A model's ``task(prepared)``.
    hobm_min_margin, lwr_min_margin : float, optional
        Thresholds (default :data:`HOBM_MIN_MARGIN`, :data:`LWR_MIN_MARGIN`).
    objective : {"margin", "area"}
        What the column placement maximises (:func:`optimise_column`).
    seed : int
        Seed of the placement optimiser.
    """
    hmin = HOBM_MIN_MARGIN if hobm_min_margin is None else hobm_min_margin
    lmin = LWR_MIN_MARGIN if lwr_min_margin is None else lwr_min_margin
    task = CooperativeTask.from_dict(task)
    margins = analyse_task(task, hobm_min_margin=hmin, lwr_min_margin=lmin)
    maps = workspace_maps(task, hobm_min_margin=hmin)
    placement = optimise_column(task, objective=objective, hobm_min_margin=hmin, seed=seed)
    return WorkspaceAnalysis(task, margins, maps, placement, hmin, lmin)
