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

Modules
-------
``task`` (the task dict parsed: :class:`CooperativeTask`, thresholds),
``lwr_ik`` (LWR forward kinematics, Jacobian margin, inverse kinematics),
``reach`` (:func:`lwr_reach`), ``margins`` (:func:`analyse_task`,
:func:`check_task`), ``areas`` (:func:`hobm_workspace_area`,
:func:`cooperative_area`), ``maps`` (:func:`workspace_maps`, grids only),
``placement`` (:func:`optimise_column`), ``analysis``
(:func:`analyse_workspace`, all of it for ``workspace.json`` and the maps).
Everything is importable from this package.

Units: m, rad, s throughout.
"""

from __future__ import annotations

from sim_backend.workspace.task import (HOBM_MIN_MARGIN, LWR_MIN_MARGIN, MIN_CLEARANCE, CooperativeTask, HobmSpec,
                                        LwrSpec)
from sim_backend.workspace.lwr_ik import LwrKinematics
from sim_backend.workspace.reach import LwrReach, lwr_reach
from sim_backend.workspace.margins import Segment, TaskMargins, analyse_task, check_task
from sim_backend.workspace.areas import AreaEstimate, cooperative_area, hobm_workspace_area
from sim_backend.workspace.maps import WorkspaceMaps, workspace_maps
from sim_backend.workspace.placement import ColumnPlacement, explain_placement, optimise_column
from sim_backend.workspace.analysis import WorkspaceAnalysis, analyse_workspace

__all__ = [
    "HOBM_MIN_MARGIN", "LWR_MIN_MARGIN", "MIN_CLEARANCE", "CooperativeTask", "HobmSpec", "LwrSpec",
    "LwrKinematics", "LwrReach", "lwr_reach", "Segment", "TaskMargins", "analyse_task", "check_task",
    "AreaEstimate", "cooperative_area", "hobm_workspace_area", "WorkspaceMaps", "workspace_maps",
    "ColumnPlacement", "explain_placement", "optimise_column", "WorkspaceAnalysis", "analyse_workspace",
]
