"""Gridded top (x-y) and side (r-z) maps of the cooperative workspace (no drawing: ``doe.report`` draws).

Part of :mod:`sim_backend.workspace` (see its docstring for the task dict and the margins).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim_backend.workspace.task import CooperativeTask, HOBM_MIN_MARGIN, HobmSpec
from sim_backend.workspace.reach import lwr_reach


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
