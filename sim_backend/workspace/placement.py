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
    grid: int | None = None,
    tie_tolerance: float = 1e-3,
) -> ColumnPlacement:
    """Place the HOBM column (x, y) where the objective is best (paper Figs. 6-7).

    Only the column moves; the links, the elbow side, the LWR and the path stay.
    The search is deterministic: the objective is evaluated on a fixed grid of
    the buildable region, and among the placements within ``tie_tolerance`` of
    the best the one nearest the naive placement is taken (the objective often
    has a plateau: many columns keep the path equally far from the elbow
    singularity, and the smallest move is the useful advice); the margin is then
    polished locally (Nelder-Mead, deterministic). ``doe run`` and ``doe
    workspace`` therefore give one answer for one study.

    The buildable region is ``bounds`` (or the default box) where the column
    keeps at least ``min_clearance`` from the LWR base axis and does not cross
    to the far side of the LWR's base: its distance from the LWR base, measured
    along the direction from the base to the naive column, stays at least
    ``min_clearance`` (or the naive placement's own, if smaller).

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
        The declared region the column may be built in [m]; default the path's
        horizontal bounding box grown by ``l1 + l2``. It always holds the naive
        placement.
    seed : int
        Seed of the area objective's Sobol samples.
    maxiter : int
        Iterations of the local polish.
    n_area : int
        Sobol samples of the LWR's slice for the area objective (fixed for all
        candidates, so the objective is deterministic).
    grid : int, optional
        Grid points per axis (default 61 for the margin, 31 for the area).
    tie_tolerance : float
        Objective values closer than this to the best count as equally good [objective unit].

    Raises
    ------
    ParameterError
        For an unknown objective, or ``"area"`` without an LWR.
    """
    task = CooperativeTask.from_dict(task)
    naive = np.asarray(task.hobm.base, dtype=float)
    value, unit = _objective(task, objective, hobm_min_margin, n_area, seed)
    clearance_gap = _clearance_rule(task.lwr, naive, min_clearance)

    def cost(cxy):
        gap = clearance_gap(cxy)
        if gap > 0:  # infeasible: worse than any feasible placement, graded towards feasibility
            return 1e3 + gap
        return -value(cxy)

    bounds = _search_box(task, naive, bounds)
    n = grid or (61 if objective == "margin" else 31)
    gx, gy = (np.linspace(b[0], b[1], n) for b in bounds)
    cands = np.vstack([naive, np.stack(np.meshgrid(gx, gy), axis=-1).reshape(-1, 2)])
    costs = np.array([cost(c) for c in cands])
    evaluations = len(cands)
    best_cost = float(costs.min())
    tied = np.flatnonzero(costs <= best_cost + tie_tolerance)
    best = cands[tied[np.argmin(np.hypot(*(cands[tied] - naive).T))]]
    if objective == "margin" and best_cost < 1e3:
        best, nfev = _polish(cost, best, bounds, maxiter)
        evaluations += nfev
    naive_cost = cost(naive)
    feasible = cost(best) < 1e3 and (objective != "margin" or value(best) >= 0)
    naive_value = value(naive) if naive_cost < 1e3 else math.nan
    best_value = value(best)
    if math.isfinite(naive_value) and best_value <= naive_value + tie_tolerance:
        best, best_value = naive, naive_value  # within the tolerance of the naive: no move is advised
    gain = best_value - naive_value if math.isfinite(naive_value) else math.nan
    return ColumnPlacement(
        objective=objective, unit=unit, naive_base=(float(naive[0]), float(naive[1])),
        naive_value=float(naive_value), best_base=(float(best[0]), float(best[1])),
        best_value=float(best_value), gain=float(gain), min_clearance=float(min_clearance),
        evaluations=int(evaluations), success=bool(feasible),
    )


def _objective(task, objective, hobm_min_margin, n_area, seed):
    """``(value, unit)``: the objective of a column at ``(x, y)``, larger is better, and its unit."""
    h, lw = task.hobm, task.lwr
    if objective == "margin":
        xy = np.unique(task.xyz[:, :2], axis=0)

        def value(cxy):
            r = np.hypot(xy[:, 0] - cxy[0], xy[:, 1] - cxy[1])
            out = np.maximum(h.r_min - r, r - h.r_max)  # > 0 outside the annulus
            if np.any(out > 0):
                return -float(out.max())
            return float(np.nanmin(_margin_of_radius(h, r)))

        return value, "-"
    if objective == "area":
        if lw is None:
            raise ParameterError("the 'area' column objective needs a task with an LWR")
        z = task.height
        pts, in_lwr, box = _lwr_slice_points(lw, z, n_area, seed)
        pts = pts[in_lwr]
        in_z = h.z_range[0] <= z <= h.z_range[1]

        def value(cxy):
            if not in_z:
                return 0.0
            return box * float(np.count_nonzero(_hobm_usable(h.with_base(cxy), pts, hobm_min_margin))) / n_area

        return value, "m^2"
    raise ParameterError(f"column objective must be 'margin' or 'area', got {objective!r}")


def _clearance_rule(lw, naive, min_clearance):
    """How far a column at ``(x, y)`` is from buildable [m] (0 when it is): near the LWR base, or past it."""
    # the side of the LWR base the column stands on: it may not be moved past the base
    axis, reach0 = None, 0.0
    if lw is not None:
        d = naive - np.asarray(lw.base[:2], dtype=float)
        if np.hypot(*d) > 0:
            axis = d / np.hypot(*d)
            reach0 = min(min_clearance, float(d @ axis))

    def clearance_gap(cxy) -> float:
        if lw is None:
            return 0.0
        gap = max(0.0, min_clearance - math.hypot(cxy[0] - lw.base[0], cxy[1] - lw.base[1]))
        if axis is not None:
            along = (cxy[0] - lw.base[0]) * axis[0] + (cxy[1] - lw.base[1]) * axis[1]
            gap += max(0.0, reach0 - along - 1e-12)
        return gap

    return clearance_gap


def _search_box(task, naive, bounds):
    """The box searched: ``bounds`` or the path's box grown by the HOBM's reach, always holding the naive column."""
    if bounds is None:
        p = task.xyz[:, :2]
        r_max = task.hobm.r_max
        return tuple((float(min(p[:, k].min() - r_max, naive[k] - 0.1)),
                      float(max(p[:, k].max() + r_max, naive[k] + 0.1))) for k in range(2))
    return tuple((float(min(b[0], naive[k])), float(max(b[1], naive[k]))) for k, b in enumerate(bounds))


def _polish(cost, best, bounds, maxiter):
    """The grid's best column polished by Nelder-Mead inside ``bounds``; and the evaluations it took."""
    from scipy import optimize

    def bounded(cxy):
        inside = all(b[0] <= v <= b[1] for v, b in zip(cxy, bounds))
        return cost(cxy) if inside else 2e3
    res = optimize.minimize(bounded, best, method="Nelder-Mead",
                            options={"xatol": 1e-6, "fatol": 1e-10, "maxiter": 20 * maxiter})
    if res.fun < cost(best) - 1e-12:
        best = np.asarray(res.x, dtype=float)
    return best, int(res.nfev)


def explain_placement(p: ColumnPlacement, hobm_min_margin: float = HOBM_MIN_MARGIN) -> str:
    """One plain sentence: what moving the column gains, in the objective's own terms."""
    moved = math.dist(p.best_base, p.naive_base)
    if p.objective == "margin":
        what = ("the smallest |sin φ2| along the path (how far the HOBM's elbow stays from "
                "fully stretched or folded, 1 = best)")
        fmt = "{:.3f}"
    else:
        what = f"the usable cooperative area at the task height (|sin φ2| >= {hobm_min_margin:g})"
        fmt = "{:.3f} m²"
    if not math.isfinite(p.gain) or moved == 0.0:
        return (f"The column as given is already the best placement found for {what}: "
                f"{fmt.format(p.naive_value)}; no move is advised.")
    return (f"Moving the column {moved:.3f} m, from [{p.naive_base[0]:.3f}, {p.naive_base[1]:.3f}] m to "
            f"[{p.best_base[0]:.3f}, {p.best_base[1]:.3f}] m (the nearest of the equally good placements "
            f"that stay on this side of the LWR's base), raises {what} from {fmt.format(p.naive_value)} to "
            f"{fmt.format(p.best_value)}.")
