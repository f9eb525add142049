"""The HOBM column placement that maximises the path's smallest margin or the usable area (paper Figs. 6-7).

Part of :mod:`sim_backend.workspace` (see its docstring for the task dict and the margins).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from sim_backend.errors import ParameterError
from sim_backend.workspace.task import CooperativeTask, HOBM_MIN_MARGIN, MIN_CLEARANCE
from sim_backend.workspace.areas import _hobm_usable, _lwr_slice_points
from sim_backend.workspace.maps import _margin_of_radius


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


def legacy_seed(seed: int) -> int:
    """A seed for APIs that take only ``0 <= seed < 2**32`` (``numpy.random.RandomState``).

    A seed in that range is used as it is (so published results stay the
    same); any larger one (a study seed may be any integer >= 0) is turned into
    a 32-bit sub-seed by :class:`numpy.random.SeedSequence`, which spreads every
    bit of it.
    """
    seed = int(seed)
    if 0 <= seed < 2**32:
        return seed
    return int(np.random.SeedSequence(abs(seed)).generate_state(1, dtype=np.uint32)[0])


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
        cost, bounds, seed=legacy_seed(seed), maxiter=maxiter, popsize=15, tol=1e-8, x0=naive,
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
