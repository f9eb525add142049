"""Singularity margins of both machines along a task's path: :func:`analyse_task` reports, :func:`check_task` refuses.

Part of :mod:`sim_backend.workspace` (see its docstring for the task dict and the margins).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from sim_backend.errors import ParameterError, TrajectoryError
from sim_backend import kinematics
from sim_backend.kinematics import fmt_point
from sim_backend.workspace.task import CooperativeTask, HOBM_MIN_MARGIN, LWR_MIN_MARGIN
from sim_backend.workspace.lwr_ik import _default_lwr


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
                f"{fmt_point(xyz[i])} m: height {xyz[i, 2]:.3f} m, the lift reaches "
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
            f"payload path leaves the LWR's reach at t = {t[i]:.3f} s, position {fmt_point(xyz[i])} m: "
            f"{why} (remaining error {m.lwr_error[i]:.3g} m); move the path or the LWR base"
        )
    raise TrajectoryError(
        f"payload path comes near an LWR singularity at t = {t[i]:.3f} s, position {fmt_point(xyz[i])} m: "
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

