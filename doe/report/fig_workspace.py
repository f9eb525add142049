"""Top and side maps of the cooperative workspace (paper §3, Figs. 5-8).

Both maps shade the HOBM's singularity margin ``|sin(phi2)|`` over its
workspace, outline the LWR's reach and the cooperative workspace (their
intersection), and draw the study's payload path over them with the stretches
:func:`sim_backend.workspace.analyse_task` flagged. The data come from
:func:`sim_backend.workspace.workspace_maps`; these functions only draw.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from doe.report._style import TARGET_COLOR, new_figure, style

#: colour map of the HOBM margin: dark = near a singularity
MARGIN_CMAP = "viridis"
LWR_COLOR = "#1f3a93"
COOP_COLOR = "white"
PATH_COLOR = "#e67e22"


def _flagged_mask(margins, t) -> np.ndarray:
    bad = np.zeros(t.size, dtype=bool)
    for seg in margins.segments:
        bad |= (t >= seg.t_start) & (t <= seg.t_end)
    return bad


def _draw_path(ax, u, v, margins, label: str) -> None:
    ax.plot(u, v, color=PATH_COLOR, lw=2.0, label=label, zorder=5)
    ax.plot(u[:1], v[:1], "o", color=PATH_COLOR, ms=5, zorder=6)
    if margins is not None:
        bad = _flagged_mask(margins, margins.t)
        if bad.any():
            uu = np.where(bad, u, np.nan)
            vv = np.where(bad, v, np.nan)
            ax.plot(uu, vv, color=TARGET_COLOR, lw=3.2, label="flagged", zorder=6)


def _shade(fig, ax, u, v, margin, threshold: float, shrink: float = 0.85):
    mesh = ax.pcolormesh(u, v, np.ma.masked_invalid(margin), cmap=MARGIN_CMAP, vmin=0.0, vmax=1.0,
                         shading="nearest", rasterized=True)
    if np.isfinite(margin).any():
        ax.contour(u, v, np.nan_to_num(margin, nan=1.0), levels=[threshold], colors=[TARGET_COLOR],
                   linewidths=0.9, linestyles="--")
    cb = fig.colorbar(mesh, ax=ax, shrink=shrink)
    cb.set_label(r"HOBM margin $|\sin\varphi_2|$", parse_math=True)
    return mesh


def _outline(ax, u, v, mask, color, ls, lw=1.3, hatch=None):
    if mask is None or not mask.any():
        return
    m = mask.astype(float)
    ax.contour(u, v, m, levels=[0.5], colors=[color], linewidths=lw, linestyles=ls)
    if hatch:
        ax.contourf(u, v, m, levels=[0.5, 1.5], colors="none", hatches=[hatch])


def _legend(ax, has_lwr: bool, threshold: float, coop_note: str = "") -> None:
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles, labels = ax.get_legend_handles_labels()
    extra = [Line2D([], [], color=TARGET_COLOR, ls="--", lw=0.9)]
    names = [rf"$|\sin\varphi_2|$ = {threshold:g}"]
    if has_lwr:
        # the outline is drawn white over the shading: the legend shows it so, on a grey face
        extra += [Line2D([], [], color=LWR_COLOR, lw=1.3),
                  Patch(facecolor="0.55", edgecolor="white", lw=1.6, hatch="..")]
        names += ["LWR reach", "cooperative workspace (white outline)" + coop_note]
    # outside the axes: the interesting region is often at the map's edge
    legend = ax.figure.legend(handles + extra, labels + names, loc="outside lower center", ncol=3,
                              framealpha=0.9, fontsize=7)
    for text in legend.get_texts():
        text.set_parse_math(text.get_text() in names)  # only the margin's own label is mathtext


def plot_top(maps, margins=None, placement=None, title: str | None = None) -> Figure:
    """Top view at the task height: HOBM margin, LWR reach, cooperative workspace, path.

    Parameters
    ----------
    maps : sim_backend.workspace.WorkspaceMaps
    margins : sim_backend.workspace.TaskMargins, optional
        Draws the flagged stretches and the points of smallest margin.
    placement : sim_backend.workspace.ColumnPlacement, optional
        Marks the optimised column and its annulus.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    task = maps.task
    h, lw = task.hobm, task.lwr
    with style():
        fig = new_figure(height=6.6)
        ax = fig.subplots()
        _shade(fig, ax, maps.x, maps.y, maps.top_margin, maps.hobm_threshold)
        if lw is not None:
            _outline(ax, maps.x, maps.y, maps.top_coop, COOP_COLOR, "-", lw=1.6, hatch="..")
            # the reach over the white outline: where the two coincide (the LWR's reach inside the
            # HOBM's) a white line on top hid the reach the legend names
            _outline(ax, maps.x, maps.y, maps.top_lwr, LWR_COLOR, "-")
            ax.plot(*lw.base[:2], "s", color=LWR_COLOR, ms=7, label="LWR base")
        ax.plot(*h.base, "k^", ms=8, label="HOBM column")
        _draw_path(ax, task.xyz[:, 0], task.xyz[:, 1], margins, "payload path")
        if margins is not None and np.isfinite(margins.hobm_min):
            ax.plot(*margins.hobm_min_xyz[:2], "x", color="k", ms=8, mew=2, zorder=7,
                    label=f"HOBM min {margins.hobm_min:.3f}")
        if margins is not None and margins.lwr_min is not None and np.isfinite(margins.lwr_min):
            # above the path (zorder 5): on the path it would otherwise never show
            ax.plot(*margins.lwr_min_xyz[:2], "+", color="white", ms=12, mew=3.2, zorder=7)
            ax.plot(*margins.lwr_min_xyz[:2], "+", color=LWR_COLOR, ms=10, mew=1.8, zorder=8,
                    label=f"LWR min {margins.lwr_min:.3f}")
        if placement is not None and placement.best_base != placement.naive_base:
            bx, by = placement.best_base
            ax.plot(bx, by, "*", color="k", mfc="gold", ms=13, zorder=7, label=f"best column ({placement.objective})")
            th = np.linspace(0, 2 * np.pi, 200)
            for k, r in enumerate((h.r_min, h.r_max)):
                ax.plot(bx + r * np.cos(th), by + r * np.sin(th), color="0.2", lw=0.8, ls=":",
                        label="HOBM reach from the best column" if k == 0 else None)
        ax.set_aspect("equal")
        xlim, ylim = [maps.x[0], maps.x[-1]], [maps.y[0], maps.y[-1]]
        if placement is not None and placement.best_base != placement.naive_base:
            # the map widens to show the best column: a legend entry must have its mark on the axes
            pad = 0.04 * max(xlim[1] - xlim[0], ylim[1] - ylim[0])
            xlim = [min(xlim[0], bx - pad), max(xlim[1], bx + pad)]
            ylim = [min(ylim[0], by - pad), max(ylim[1], by + pad)]
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_title(title or f"Cooperative workspace, top view at z = {maps.z:.3f} m "
                              f"(area {maps.coop_area:.2f} m²)")
        _legend(ax, lw is not None, maps.hobm_threshold)
    return fig


def plot_side(maps, margins=None, title: str | None = None) -> Figure:
    """Side view: the vertical section through the HOBM column towards the LWR base.

    The horizontal axis ``s`` is the signed distance from the column along
    ``maps.side_dir``; the HOBM margin depends on ``|s|`` only, and the LWR reach
    is exact in this section. The path is drawn at its true distance from the
    column (signed by the side of the column it is on), so its HOBM shading is
    exact wherever it lies.

    Parameters
    ----------
    maps : sim_backend.workspace.WorkspaceMaps
    margins : sim_backend.workspace.TaskMargins, optional
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    task = maps.task
    h, lw = task.hobm, task.lwr
    e = np.asarray(maps.side_dir)
    rel = task.xyz[:, :2] - np.asarray(h.base)
    side = np.where(rel @ e >= 0, 1.0, -1.0)
    s_path = side * np.hypot(rel[:, 0], rel[:, 1])
    # height from the section's aspect (equal scales): no empty band above or below the map
    ratio = float(maps.zs[-1] - maps.zs[0]) / float(maps.s[-1] - maps.s[0])
    height = float(np.clip(0.72 * 6.5 * ratio + 1.7, 3.0, 7.5))
    with style():
        fig = new_figure(height=height)
        ax = fig.subplots()
        _shade(fig, ax, maps.s, maps.zs, maps.side_margin, maps.hobm_threshold, shrink=0.7)
        if lw is not None:
            _outline(ax, maps.s, maps.zs, maps.side_coop, COOP_COLOR, "-", lw=1.6, hatch="..")
            # the reach over the white outline: where the two coincide (the LWR's reach inside the
            # HOBM's) a white line on top hid the reach the legend names
            _outline(ax, maps.s, maps.zs, maps.side_lwr, LWR_COLOR, "-")
            ax.plot(maps.lwr_offset, lw.base[2], "s", color=LWR_COLOR, ms=7, label="LWR base")
        ax.axvline(0.0, color="k", lw=2.5, label="HOBM column")
        _draw_path(ax, s_path, task.xyz[:, 2], margins, "payload path (distance from column)")
        ax.set_aspect("equal")
        ax.set_xlim(maps.s[0], maps.s[-1])
        ax.set_ylim(maps.zs[0], maps.zs[-1])
        ax.set_xlabel("s: signed distance from the HOBM column towards the LWR [m]")
        ax.set_ylabel("z [m]")
        ax.set_title(title or "Cooperative workspace, side view (r-z)")
        # the LWR cannot reach the column of space straight above and below its base (its
        # shoulder singularity): the outline runs round it, a white stripe over the shading
        _legend(ax, lw is not None, maps.hobm_threshold,
                coop_note=";\nthe stripe above the LWR base is outside its reach")
    return fig


__all__ = ["plot_top", "plot_side", "write_workspace_maps"]


def write_workspace_maps(analysis, out: Path, svg: bool = False) -> list[Path]:
    """Draw the top and side maps of a workspace analysis into ``out``.

    Parameters
    ----------
    analysis : sim_backend.workspace.WorkspaceAnalysis
        From :func:`sim_backend.workspace.analyse_workspace`; nothing is computed here.
    out : Path
        Folder (created if needed).
    svg : bool
        Write an SVG copy of each map beside its PNG (``[report] svg``, ``--svg``).

    Returns
    -------
    list of Path
        ``workspace_top.png`` and ``workspace_side.png`` (and their ``.svg``).
    """
    from doe.report._style import parallel_saves, save_async

    out = Path(out)
    with parallel_saves():  # both maps at once
        pending = [save_async(plot_top(analysis.maps, analysis.margins, analysis.placement), out, "workspace_top",
                              svg=svg),
                   save_async(plot_side(analysis.maps, analysis.margins), out, "workspace_side", svg=svg)]
        for f in pending:
            f.result()
    return [out / f"{name}.{ext}" for name in ("workspace_top", "workspace_side")
            for ext in (("png", "svg") if svg else ("png",))]
