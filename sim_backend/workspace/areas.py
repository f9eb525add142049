"""Areas of the HOBM's annulus, the LWR's slice and the cooperative workspace, by Sobol sampling.

Part of :mod:`sim_backend.workspace` (see its docstring for the task dict and the margins).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim_backend import kinematics
from sim_backend.workspace.task import CooperativeTask, HobmSpec, LwrSpec
from sim_backend.workspace.reach import lwr_reach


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
