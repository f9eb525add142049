"""Figures of a fitted response surface: contours, limits, the tuned factor's window.

Every figure is computed from the loaded surrogate (``rs.predict``,
``rs.limit``, ``rs.window``, ``rs.optimum``) and the design points in
``design.csv``; nothing is simulated.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import matplotlib
import numpy as np
import pandas as pd
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Rectangle
from matplotlib.ticker import MaxNLocator

from doe.report._style import (A4_WIDTH_IN, INFEASIBLE_COLOR, TARGET_COLOR, new_figure, pretty_unit, quantity,
                               style, unit_label)
from doe.report.labels import display, wrap

#: grid resolution of contour maps (points per axis)
GRID = 81
#: points per axis of the limit map: each is a root search on the surrogate (a GP's scan costs
#: far more than a quadratic's closed form), and a filled contour of a smooth limit needs fewer
MAP_GRID = 41
#: tolerance on coded values when deciding that a design point lies on a slice
ON_SLICE = 1e-6
#: font size of the inline labels of the target contour (the figure's 8-9 pt lettering)
CONTOUR_LABEL_PT = 8.5


@dataclass(frozen=True)
class Roles:
    """Which factor is solved for, which one is tuned, and the rest."""

    solve: str | None
    tune: str | None
    others: tuple[str, ...]
    #: "upper": the limit is the largest feasible value of solve; "lower": the smallest
    side: str = "upper"

    @property
    def sweep(self) -> str | None:
        """The limit figures' horizontal axis: the tuned factor, else the first other factor."""
        return self.tune or (self.others[0] if self.others else None)

    @property
    def curves(self) -> str | None:
        """The factor with one limit curve per level (the map's vertical axis), or None."""
        rest = [f for f in self.others if f != self.sweep]
        return rest[0] if rest else None

    @property
    def held(self) -> tuple[str, ...]:
        """Factors held at their centre in the limit figures."""
        return tuple(f for f in self.others if f not in (self.sweep, self.curves))


def roles(factors, solve: str | None, side: str = "upper", tune: str | None = None) -> Roles:
    """Assign the factors' roles in the limit and window figures.

    ``solve`` is the study's ``[analysis] solve`` factor and ``tune`` its
    ``[analysis] tune`` factor (the model's declared defaults unless the study
    sets them); either is dropped when it is not a factor of the surrogate.
    """
    solve = solve if solve in factors else None
    tune = tune if tune in factors and tune != solve else None
    others = tuple(f for f in factors if f not in (solve, tune))
    return Roles(solve, tune, others, side)


def centre(rs, f: str) -> float:
    lo, hi = rs.coding[f]
    return 0.5 * (lo + hi)


def span(rs, design: pd.DataFrame | None, f: str) -> tuple[float, float]:
    """Plot range of factor ``f``: the coded cube, widened to every design point."""
    lo, hi = rs.coding[f]
    if design is not None and f in design.columns:
        lo = min(lo, float(design[f].min()))
        hi = max(hi, float(design[f].max()))
    pad = 0.03 * (hi - lo)  # so that points on the edge are not cut in half
    return float(lo - pad), float(hi + pad)


def _levels(rs, f: str) -> list[tuple[str, float, float]]:
    """(label, natural value, coded value) at the low, centre and high level."""
    lo, hi = rs.coding[f]
    return [("low", lo, -1.0), ("centre", 0.5 * (lo + hi), 0.0), ("high", hi, 1.0)]


def contour_pair(rs, design, a: str, b: str, target: float) -> Figure:
    """Predicted response over factors ``a`` x ``b``; one panel per level of each other factor.

    The target contour is drawn thick and the side above it (infeasible)
    hatched; design points on the slice are marked, the others shown projected.
    """
    units = rs.units
    rest = [f for f in rs.factors if f not in (a, b)]
    third = rest[0] if rest else None
    panels = _levels(rs, third) if third else [("", None, None)]
    xa = np.linspace(*span(rs, design, a), GRID)
    xb = np.linspace(*span(rs, design, b), GRID)
    A, B = np.meshgrid(xa, xb)

    grids = []
    for _, val, _ in panels:
        kw = {f: centre(rs, f) for f in rest}
        if third:
            kw[third] = val
        kw[a], kw[b] = A, B
        grids.append(np.asarray(rs.predict(**kw), dtype=float))
    zmin = min(float(np.nanmin(g)) for g in grids)
    zmax = max(float(np.nanmax(g)) for g in grids)
    levels = MaxNLocator(nbins=12).tick_values(zmin, zmax)
    norm = Normalize(levels[0], levels[-1])

    with style():
        fig = new_figure(height=3.3 if third else 4.4)
        axes = fig.subplots(1, len(panels), sharey=True, squeeze=False)[0]
        for ax, (label, val, coded), Z in zip(axes, panels, grids):
            cs = ax.contourf(A, B, Z, levels=levels, cmap="viridis", norm=norm)
            ax.contour(A, B, Z, levels=levels, colors="k", linewidths=0.3, alpha=0.5)
            if zmin <= target <= zmax:
                ax.contourf(A, B, Z, levels=[target, max(zmax, target) + 1.0], colors="none",
                            hatches=["////"])
                ax.contourf(A, B, Z, levels=[target, max(zmax, target) + 1.0],
                            colors=[INFEASIBLE_COLOR], alpha=0.35)
                tc = ax.contour(A, B, Z, levels=[target], colors=TARGET_COLOR, linewidths=2.2)
                # a %-format, not a lambda: the figure is pickled to the process that saves it
                unit = pretty_unit(units.get(rs.response, "")).replace("%", "%%")
                labels = ax.clabel(tc, fmt=f"%g {unit}".strip(), fontsize=CONTOUR_LABEL_PT, colors=TARGET_COLOR)
                for t in labels:  # red on the colour map's teal is hard to read: a white box under it
                    t.set_bbox(dict(facecolor="white", edgecolor="none", alpha=0.85, pad=0.6))
            # the design range (the coded cube) inside axes widened to every design point
            (la, ha), (lb, hb) = rs.coding[a], rs.coding[b]
            ax.add_patch(Rectangle((la, lb), ha - la, hb - lb, fill=False, edgecolor="white", lw=1.2,
                                   ls="--", zorder=5))
            if design is not None and {a, b}.issubset(design.columns):
                if third and f"{third}_coded" in design.columns:
                    on = np.abs(design[f"{third}_coded"].to_numpy(float) - coded) < ON_SLICE
                else:
                    on = np.ones(len(design), bool)
                ax.scatter(design.loc[~on, a], design.loc[~on, b], s=10, marker="x",
                           color="0.85", linewidths=0.8, zorder=3)
                ax.scatter(design.loc[on, a], design.loc[on, b], s=18, facecolor="white",
                           edgecolor="k", linewidths=0.8, zorder=4)
            ax.set_xlabel(unit_label(a, units.get(a)))
            if third:
                ax.set_title(f"{label}: {val:.4g} {pretty_unit(units.get(third, ''))}".strip())
        axes[0].set_ylabel(unit_label(b, units.get(b)))
        if third:
            # wrapped to the page width: a long response name must not run off the canvas
            fig.suptitle(wrap(f"Predicted {display(rs.response)} over {display(a)} and {display(b)}, "
                              f"{display(third)} at its low, centre and high level", A4_WIDTH_IN - 0.3, 9.5),
                         fontsize=9.5)
        cb = fig.colorbar(cs, ax=list(axes), shrink=0.95, pad=0.02)
        # the colour bar is as tall as the panels (about 60 % of the figure): wrap its label to that
        cb.set_label(wrap(unit_label("predicted " + display(rs.response), units.get(rs.response)),
                          0.62 * fig.get_figheight(), 9))
        handles = [
            Line2D([], [], color=TARGET_COLOR, lw=2.2,
                   label=f"target {target:g} {pretty_unit(units.get(rs.response, ''))}".strip()),
            Patch(facecolor=INFEASIBLE_COLOR, alpha=0.35, hatch="////", label="above target (infeasible)"),
            Line2D([], [], ls="", marker="o", mfc="white", mec="k", label="design point on this slice"),
            Line2D([], [], ls="", marker="x", color="0.6", label="design point, other slice"),
            Patch(facecolor="none", edgecolor="0.3", ls="--", label="design range"),
        ]
        fig.legend(handles=handles, loc="outside lower center", ncol=2, frameon=False)
    return fig


def contour_figures(rs, design, target: float) -> dict[str, Figure]:
    """One contour figure per factor pair, keyed ``contour_<a>_<b>``."""
    return {f"contour_{a}_{b}": contour_pair(rs, design, a, b, target)
            for a, b in itertools.combinations(rs.factors, 2)}


def _limit(rs, solve, target, side="upper", **fixed):
    res = rs.limit(solve, target=target, side=side, at=fixed)
    value = np.asarray(res.value, dtype=float)
    status = np.asarray(res.status, dtype=object)
    return value, np.broadcast_to(status, value.shape)


def other_levels(rs, f: str, n: int = 5) -> np.ndarray:
    """``n`` evenly spaced values of ``f`` over its coded range (low to high)."""
    lo, hi = rs.coding[f]
    return np.linspace(lo, hi, n)


def limit_curves(rs, design, r: Roles, target: float) -> Figure:
    """The solve factor's limit against ``r.sweep``, one curve per level of ``r.curves`` (paper Fig. 11).

    The title spans the axes only and the legend sits below them, so neither
    runs into the other; the dotted style gets a legend entry only when some
    curve is dotted.
    """
    units = rs.units
    x = np.linspace(*rs.coding[r.sweep], 201)
    fixed_other = r.curves
    levels = other_levels(rs, fixed_other) if fixed_other else [None]
    rest = list(r.held)
    with style():
        fig = new_figure(height=4.2)
        ax = fig.subplots()
        cmap = matplotlib.colormaps["plasma"]
        any_dotted = False
        for i, lev in enumerate(levels):
            kw = {f: centre(rs, f) for f in rest}
            kw[r.sweep] = x
            if fixed_other:
                kw[fixed_other] = lev
            value, status = _limit(rs, r.solve, target, r.side, **kw)
            inside = status == "inside"
            color = cmap(0.85 * i / max(len(levels) - 1, 1))
            label = quantity(fixed_other, lev, units.get(fixed_other)) if fixed_other else None
            if label is None and np.any(inside):
                label = f"{display(r.solve)} limit"
            ax.plot(x, np.where(inside, value, np.nan), color=color, label=label if np.any(inside) else None)
            dotted = ~inside & np.isfinite(value)
            if np.any(dotted):
                any_dotted = True
                ax.plot(x, np.where(dotted, value, np.nan), color=color, ls=":", lw=1.0,
                        label=None if np.any(inside) else label)
        lo, hi = rs.coding[r.solve]
        ax.axhspan(lo, hi, color="#eef3f8", zorder=0, label=f"design range of {display(r.solve)}")
        ax.set_xlabel(unit_label(r.sweep, units.get(r.sweep)))
        ax.set_ylabel(unit_label(f"{display(r.solve)} limit", units.get(r.solve)))
        which = "Largest" if r.side == "upper" else "Smallest"
        held = ", ".join(quantity(f, centre(rs, f), units.get(f)) for f in rest)
        ax.set_title(wrap(f"{which} {display(r.solve)} with predicted {display(rs.response)}"
                          f" ≤ {target:g} {pretty_unit(units.get(rs.response, ''))}".rstrip()
                          + (f" ({held})" if held else ""), A4_WIDTH_IN - 0.8, 9.5))
        if any_dotted:
            edge = "top" if r.side == "upper" else "bottom"
            ax.plot([], [], color="k", ls=":", lw=1.0, label=f"whole range meets the target (limit = {edge} of range)")
        fig.legend(loc="outside lower center", frameon=False, ncol=3)
    return fig


def limit_map(rs, r: Roles, target: float) -> Figure:
    """Map of the solve factor's limit over (``r.sweep``, ``r.curves``)."""
    units = rs.units
    other = r.curves
    x = np.linspace(*rs.coding[r.sweep], MAP_GRID)
    y = np.linspace(*rs.coding[other], MAP_GRID)
    X, Y = np.meshgrid(x, y)
    kw = {f: centre(rs, f) for f in r.held}
    value, status = _limit(rs, r.solve, target, r.side, **{r.sweep: X, other: Y}, **kw)
    inside = status == "inside"
    with style():
        fig = new_figure(height=4.0)
        ax = fig.subplots()
        finite = np.isfinite(value)
        Z = np.where(finite, value, np.nan)
        if np.any(finite):
            levels = MaxNLocator(nbins=12).tick_values(np.nanmin(Z), np.nanmax(Z))
            if len(np.unique(levels)) < 2:
                levels = np.array([np.nanmin(Z) - 0.5, np.nanmin(Z) + 0.5])
            cs = ax.contourf(X, Y, Z, levels=levels, cmap="viridis")
            lines = ax.contour(X, Y, Z, levels=levels, colors="k", linewidths=0.4)
            ax.clabel(lines, fmt="%.3g", fontsize=CONTOUR_LABEL_PT - 0.5)
            cb = fig.colorbar(cs, ax=ax)
            cb.set_label(unit_label(f"{display(r.solve)} limit", units.get(r.solve)))
        handles = []
        for st, hatch in (("none", "xxxx"), ("other", "....")):
            mask = (~inside) & (~finite if st == "none" else finite)
            if np.any(mask):
                ax.contourf(X, Y, mask.astype(float), levels=[0.5, 1.5], colors="none", hatches=[hatch])
                names = sorted(set(status[mask].tolist()))
                handles.append(Patch(facecolor="white", edgecolor="k", hatch=hatch,
                                     label="status: " + ", ".join(names)))
        ax.set_xlabel(unit_label(r.sweep, units.get(r.sweep)))
        ax.set_ylabel(unit_label(other, units.get(other)))
        held = ", ".join(quantity(f, centre(rs, f), units.get(f)) for f in r.held)
        title = (f"{display(r.solve)} limit for {display(rs.response)}"
                 f" = {target:g} {pretty_unit(units.get(rs.response, ''))}".rstrip() + (f" ({held})" if held else ""))
        ax.set_title(wrap(title[:1].upper() + title[1:], A4_WIDTH_IN - 1.2, 9.5))
        if handles:
            ax.legend(handles=handles, loc="upper right", frameon=True, framealpha=0.85)
    return fig


def window_figure(rs, r: Roles, target: float) -> Figure:
    """Predicted response against the tuned factor, with its feasible window and optimum.

    Curves at the solve factor's low, centre and high levels, the other factors
    at their centre; under the curves, a bar in each curve's colour spans that
    level's feasible window (prediction at or below the target), and a diamond
    marks each level's optimum. A level without a window says so in the legend.
    """
    units = rs.units
    x = np.linspace(*rs.coding[r.tune], 301)
    fixed = {f: centre(rs, f) for f in r.others}
    with style():
        fig = new_figure(height=4.4)
        ax = fig.subplots()
        colors = ["#1f77b4", "#2ca02c", "#ff7f0e"]
        solve_levels = _levels(rs, r.solve) if r.solve else [("", None, None)]
        bars = []
        for (label, val, _), color in zip(solve_levels, colors):
            kw = dict(fixed)
            if r.solve:
                kw[r.solve] = val
            y = np.asarray(rs.predict(**{r.tune: x}, **kw), dtype=float)
            win = _intervals(rs.window(r.tune, target=target, at=kw))
            name = quantity(r.solve, val, units.get(r.solve)) if r.solve else "prediction"
            ax.plot(x, y, color=color, label=name + ("" if win else " (no feasible window)"))
            if label in ("centre", "") and rs.supports["interval"]:
                iv = rs.predict_interval(**{r.tune: x}, **kw)
                lo_b, hi_b = _interval_bounds(iv)
                ax.fill_between(x, lo_b, hi_b, color=color, alpha=0.15, lw=0,
                                label="95 % prediction interval" + (" (centre)" if label else ""))
            bars.append((win, color, name))
            opt = rs.optimum(r.tune, at=kw)
            ov = float(np.asarray(opt.value))
            ax.plot([ov], [float(np.asarray(opt.predicted))], marker="D", color=color, mec="k", ms=6, ls="",
                    zorder=5, label="optimum " + quantity(r.tune, ov, units.get(r.tune)))
        ax.axhline(target, color=TARGET_COLOR, lw=1.6, ls="--",
                   label=f"target {target:g} {pretty_unit(units.get(rs.response, ''))}".strip())
        # the windows as bars along the bottom of the axes, one row per level that has one,
        # in a band the curves are lifted clear of
        rows = sum(bool(win) for win, _, _ in bars)
        if rows:
            lo, hi = ax.get_ylim()
            f0 = 0.05 + 0.035 * rows
            ax.set_ylim(lo - f0 / (1.0 - f0) * (hi - lo), hi)
        trans = ax.get_xaxis_transform()
        row = 0
        for win, color, name in bars:
            for k, (a, b) in enumerate(win):
                ax.plot([a, b], [0.03 + 0.035 * row] * 2, transform=trans, color=color, lw=5,
                        solid_capstyle="butt", label="feasible window, " + name if k == 0 else None)
            row += bool(win)
        ax.set_xlabel(unit_label(r.tune, units.get(r.tune)))
        ax.set_ylabel(wrap(unit_label("predicted " + display(rs.response), units.get(rs.response)), 3.0, 9))
        where = ", ".join(quantity(f, v, units.get(f)) for f, v in fixed.items())
        ax.set_title(wrap(f"Feasible {display(r.tune)} window and optimum" + (f" ({where})" if where else ""),
                          A4_WIDTH_IN - 0.8, 9.5))
        fig.legend(loc="outside lower center", frameon=False, fontsize=7, ncol=2)
    return fig


def window_across(rs, r: Roles, target: float, n: int = 7) -> pd.DataFrame:
    """The tuned factor's window and optimum at ``n`` levels of the solve factor, low to high.

    The other factors are at their centre.

    Returns
    -------
    DataFrame
        One row per level: the solve factor's value, ``window`` (the feasible
        intervals of the tuned factor as ``[(lo, hi), ...]``, empty when none),
        ``window_status``, ``optimum`` (value of the tuned factor), ``predicted``
        (at the optimum) and ``optimum_status``.
    """
    s = np.linspace(*rs.coding[r.solve], n)
    kw = {f: centre(rs, f) for f in r.others}
    win = rs.window(r.tune, target=target, at={r.solve: s, **kw})
    opt = rs.optimum(r.tune, at={r.solve: s, **kw})
    iv = np.asarray(win.intervals, dtype=float).reshape(n, -1, 2)
    rows = []
    for i in range(n):
        pieces = [(float(a), float(b)) for a, b in iv[i] if np.isfinite(a)]
        rows.append({r.solve: float(s[i]), "window": pieces,
                     "window_status": str(np.broadcast_to(np.asarray(win.status, dtype=object), (n,))[i]),
                     "optimum": float(np.asarray(opt.value, float).reshape(n)[i]),
                     "predicted": float(np.asarray(opt.predicted, float).reshape(n)[i]),
                     "optimum_status": str(np.broadcast_to(np.asarray(opt.status, dtype=object), (n,))[i])})
    return pd.DataFrame(rows)


def window_exists(rs, r: Roles, target: float, n: int = 81) -> list[tuple[float, float]]:
    """Stretches of the solve factor's range over which the tuned factor has a feasible window.

    The other factors are at their centre. A window exists where the smallest
    prediction over the tuned factor's range (:meth:`optimum`) is at or below
    the target; the ends of each stretch are found by root-finding on that
    minimum between the ``n`` levels of a scan, every end at once (SciPy's
    Chandrupatla finder, :func:`scipy.optimize.elementwise.find_root`: each of
    its steps is one vectorised :meth:`optimum`, where a scalar root finder per
    end called a Gaussian process's prediction a thousand times).

    Returns
    -------
    list of (low, high)
        In the solve factor's natural units, low to high; empty when no level has a window.
    """
    kw = {f: centre(rs, f) for f in r.others}

    def gap(v):
        v = np.asarray(v, float)
        return np.asarray(rs.optimum(r.tune, at={r.solve: v.ravel(), **kw}).predicted,
                          float).reshape(v.shape) - target

    s = np.linspace(*rs.coding[r.solve], n)
    ok = gap(s) <= 0.0
    spans, brackets = [], []  # (i, j) level indices of each stretch; (a, b) of each end to find
    i = 0
    while i < n:
        if not ok[i]:
            i += 1
            continue
        j = i
        while j + 1 < n and ok[j + 1]:
            j += 1
        spans.append((i, j))
        if i > 0:
            brackets.append((s[i - 1], s[i], s[i]))  # (a, b, its feasible end)
        if j < n - 1:
            brackets.append((s[j], s[j + 1], s[j]))
        i = j + 1
    roots = iter(())
    if brackets:
        from scipy.optimize import elementwise

        a, b, feasible = (np.array(x) for x in zip(*brackets))
        res = elementwise.find_root(gap, (a, b), tolerances={
            "xatol": 1e-12 * max(1.0, float(np.max(np.abs(s)))), "xrtol": 0.0})
        # a bracket the finder did not close keeps the scan's feasible level
        roots = iter(np.where((res.status == 0) & np.isfinite(res.x), np.clip(res.x, a, b), feasible))
    out = []
    for i, j in spans:
        lo = s[i] if i == 0 else next(roots)
        hi = s[j] if j == n - 1 else next(roots)
        out.append((float(lo), float(hi)))
    return out


def window_range_figure(rs, r: Roles, target: float) -> Figure:
    """The tuned factor's feasible window and optimum across the solve factor's whole range.

    Horizontal axis: the solve factor; vertical: the tuned factor. Shaded where
    the predicted response is at or below the target (the window at each value
    of the solve factor is the shaded vertical section); the line is the
    optimum. The other factors are at their centre.
    """
    units = rs.units
    xs = np.linspace(*rs.coding[r.solve], GRID)
    ys = np.linspace(*rs.coding[r.tune], GRID)
    X, Y = np.meshgrid(xs, ys)
    kw = {f: centre(rs, f) for f in r.others}
    Z = np.asarray(rs.predict(**{r.solve: X, r.tune: Y}, **kw), dtype=float)
    opt = rs.optimum(r.tune, at={r.solve: xs, **kw})
    with style():
        fig = new_figure(height=4.0)
        ax = fig.subplots()
        feasible = (Z <= target).astype(float)
        handles = []
        if feasible.any():
            ax.contourf(X, Y, feasible, levels=[0.5, 1.5], colors=["#cfe8cf"])
            handles.append(Patch(facecolor="#cfe8cf", label=f"feasible window (predicted ≤ {target:g}"
                                 f" {pretty_unit(units.get(rs.response, ''))})".replace(" )", ")")))
        if (~feasible.astype(bool)).any():
            ax.contourf(X, Y, 1.0 - feasible, levels=[0.5, 1.5], colors=[INFEASIBLE_COLOR], alpha=0.35,
                        hatches=["////"])
            handles.append(Patch(facecolor=INFEASIBLE_COLOR, alpha=0.35, hatch="////",
                                 label="above target (infeasible)"))
        if feasible.any() and (~feasible.astype(bool)).any():
            ax.contour(X, Y, Z, levels=[target], colors=TARGET_COLOR, linewidths=1.6)
            handles.append(Line2D([], [], color=TARGET_COLOR, lw=1.6, label="window edge"))
        ax.plot(xs, np.asarray(opt.value, float).reshape(xs.shape), color="k", lw=1.6)
        handles.append(Line2D([], [], color="k", lw=1.6, label=f"optimal {display(r.tune)}"))
        ax.set_xlim(xs[0], xs[-1])
        ax.set_ylim(ys[0], ys[-1])
        ax.set_xlabel(unit_label(r.solve, units.get(r.solve)))
        ax.set_ylabel(unit_label(r.tune, units.get(r.tune)))
        where = ", ".join(quantity(f, v, units.get(f)) for f, v in kw.items())
        ax.set_title(wrap(f"Feasible {display(r.tune)} window and optimum across the {display(r.solve)} range"
                          + (f" ({where})" if where else ""), A4_WIDTH_IN - 0.5, 9.5))
        fig.legend(handles=handles, loc="outside lower center", frameon=False, ncol=2)
    return fig


def _interval_bounds(iv):
    """Lower and upper bound arrays of ``rs.predict_interval``'s result (a (low, high) pair)."""
    lo, hi = iv
    return np.asarray(lo, float), np.asarray(hi, float)


def _intervals(win) -> list[tuple[float, float]]:
    iv = win.intervals
    if iv is None:
        return []
    out = []
    for pair in list(iv):
        a, b = pair
        out.append((float(a), float(b)))
    return out
