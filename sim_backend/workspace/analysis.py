"""The whole workspace analysis of a task, as ``doe run`` and ``doe workspace`` use it.

Part of :mod:`sim_backend.workspace` (see its docstring for the task dict and the margins).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

from sim_backend.workspace.task import CooperativeTask, HOBM_MIN_MARGIN, LWR_MIN_MARGIN
from sim_backend.workspace.margins import TaskMargins, analyse_task
from sim_backend.workspace.maps import WorkspaceMaps, workspace_maps
from sim_backend.workspace.placement import ColumnPlacement, explain_placement, optimise_column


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
                "explanation": explain_placement(placement, self.hobm_threshold),
            },
        }


def analyse_workspace(task, *, hobm_min_margin: float | None = None, lwr_min_margin: float | None = None,
                      objective: str = "margin", seed: int = 0,
                      margins: TaskMargins | None = None,
                      progress: Callable[[int, int], None] | None = None) -> WorkspaceAnalysis:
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
    margins : TaskMargins, optional
        The margins of this task with these thresholds, if already computed
        (:func:`check_task` returns them): the path's inverse kinematics is then
        not solved a second time.
    progress : callable, optional
        ``progress(done, total)`` after each part of the analysis (the margins
        when not given, the maps, the placement), and ``(0, total)`` first.
    """
    hmin = HOBM_MIN_MARGIN if hobm_min_margin is None else hobm_min_margin
    lmin = LWR_MIN_MARGIN if lwr_min_margin is None else lwr_min_margin
    task = CooperativeTask.from_dict(task)
    total = 3 if margins is None else 2
    tell = progress if progress is not None else (lambda done, total: None)
    tell(0, total)
    if margins is None:
        margins = analyse_task(task, hobm_min_margin=hmin, lwr_min_margin=lmin)
        tell(1, total)
    maps = workspace_maps(task, hobm_min_margin=hmin)
    tell(total - 1, total)
    placement = optimise_column(task, objective=objective, hobm_min_margin=hmin, seed=seed)
    tell(total, total)
    return WorkspaceAnalysis(task, margins, maps, placement, hmin, lmin)
