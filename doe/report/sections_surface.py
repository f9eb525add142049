"""The response-surface section: contours, limit curves and map, the limit grid, the window and the optimum.

All of one surrogate, the headline, so that every number shown comes from the
model the answer is.
"""

from __future__ import annotations

import functools
import itertools

import numpy as np
import pandas as pd

from doe.report import fig_surface as fs
from doe.report.answer import _warning_line, headline_surrogate
from doe.report.figure_keys import FIT_INPUTS, figure_key
from doe.report.html import Page, esc, fmt, p, table
from doe.report.inputs import StudyFolder
from doe.report.labels import display, warning_title
from doe.report.words import _capital, _head, _q, _scalar, _unit


def surface_section(page: Page, sf: StudyFolder, units: dict, rs=None) -> None:
    """Contours, limit curves, limit map and table, window and optimum: all of one surrogate ``rs``.

    ``rs`` is the headline (``surrogate.json``: the refined surrogate where there is
    one), so that every number the page shows comes from the model the answer is.
    """
    rs = headline_surrogate(sf) if rs is None else rs
    target = sf.target
    r = fs.roles(rs.factors, sf.solve_for, sf.side, sf.tune)
    sec = page.section("surface", f"Response surface of {display(rs.response)}")
    sec.parts.append(p(
        f"Predicted {display(rs.response)} of the fitted {rs.kind} surrogate over each pair of factors, the remaining "
        f"factor at its low, centre and high level. The {fmt(target)}{_unit(units, rs.response)} target contour is "
        "drawn in red and the region above it hatched."))
    for a, b in itertools.combinations(rs.factors, 2):
        name = f"contour_{a}_{b}"
        page.figure(sec, name, functools.partial(fs.contour_pair, rs, sf.design, a, b, target),
                    f"Predicted {display(rs.response)} over {display(a)} and "
                    f"{display(b)}; circles: design points on the slice, crosses: "
                    "design points of other slices, projected.",
                    key=figure_key(sf, name, FIT_INPUTS))
    if r.solve and r.sweep and np.isfinite(target):
        sec2 = page.section("limit-curves", f"{_capital(r.solve)} limit for {fmt(target)}"
                                       f"{_unit(units, rs.response)}")
        per = f", for several {display(r.curves)} values" if r.curves else ""
        warning = _warning_line(rs, "the refined surrogate" if sf.refined is not None else "this surrogate")
        caution = f"{warning}. " if warning else ""

        def curves():
            fig = fs.limit_curves(rs, sf.design, r, target)
            if warning:
                warning_title(fig, warning)
            return fig

        if warning:
            sec2.parts.append(f'<p class="warn limit-warning"><b>{esc(warning)}</b>: its limits '
                              "below may be far from the simulator's.</p>")
        page.figure(sec2, "limit_vs_" + r.sweep, curves,
                    f"{caution}{'Largest' if r.side == 'upper' else 'Smallest'} {display(r.solve)} keeping the predicted "
                    f"{display(rs.response)} at or below "
                    f"{fmt(target)}{_unit(units, rs.response)} against {display(r.sweep)}{per} "
                    "(paper Fig. 11). Dotted: the whole range meets the target (limit at the range's "
                    f"{'high' if r.side == 'upper' else 'low'} end).",
                    key=figure_key(sf, "limit_vs_" + r.sweep, FIT_INPUTS))
        if r.curves:
            def limit_map():
                fig = fs.limit_map(rs, r, target)
                if warning:
                    warning_title(fig, warning)
                return fig

            page.figure(sec2, "limit_map", limit_map,
                        f"{caution}Map of the {display(r.solve)} limit over ({display(r.sweep)}, {display(r.curves)}).",
                        key=figure_key(sf, "limit_map", FIT_INPUTS))
        sec2.parts.append(limit_grid_table(rs, r, target, units))
    if r.tune and np.isfinite(target):
        sec3 = page.section("window", f"Feasible {display(r.tune)} window and optimal {display(r.tune)}")
        page.figure(sec3, "window_" + r.tune, functools.partial(fs.window_figure, rs, r, target),
                    f"Predicted {display(rs.response)} against {display(r.tune)} at the nominal values of the other "
                    f"factors{f' and three levels of {display(r.solve)}' if r.solve else ''}: each level's feasible "
                    "window (the bar in its colour under the curves) and optimum (diamonds).",
                    key=figure_key(sf, "window_" + r.tune, FIT_INPUTS))
        sec3.parts.append(optimum_table(rs, r, target, units))
        if r.solve:
            page.figure(sec3, f"window_range_{r.tune}", functools.partial(fs.window_range_figure, rs, r, target),
                        f"Feasible {display(r.tune)} window (shaded) and optimal {display(r.tune)} (line) across the whole "
                        f"{display(r.solve)} range, the other factors at their centre.",
                        key=figure_key(sf, f"window_range_{r.tune}", FIT_INPUTS))
            sec3.parts.append(window_across_table(rs, r, target, units))


def limit_grid_table(rs, r, target, units) -> str:
    rows = []
    other = r.curves
    for lev in (fs.other_levels(rs, other, 3) if other else [None]):
        for tv in fs.other_levels(rs, r.sweep, 5):
            kw = {r.sweep: tv, **{f: fs.centre(rs, f) for f in r.held}}
            row = {_head(r.sweep, units, r.sweep): tv}
            if other:
                kw[other] = lev
                row[_head(other, units, other)] = lev
            res = rs.limit(r.solve, target=target, side=r.side, at=kw)
            row.update({_head(f"{r.solve} limit", units, r.solve): float(_scalar(res.value)),
                        _head(f"predicted {rs.response}", units, rs.response): float(_scalar(res.predicted)),
                        "status": str(_scalar(res.status))})
            rows.append(row)
    return table(pd.DataFrame(rows), table_id="limit-grid",
                 caption=f"{r.solve} limit (rs.limit) at a grid of {r.sweep}" + (f" and {other}" if other else ""))


def optimum_table(rs, r, target, units) -> str:
    rows = []
    fixed = {f: fs.centre(rs, f) for f in r.others}
    levels = fs._levels(rs, r.solve) if r.solve else [("", None, None)]
    for _, val, _ in levels:
        kw = dict(fixed)
        if r.solve:
            kw[r.solve] = val
        opt = rs.optimum(r.tune, at=kw)
        win = rs.window(r.tune, target=target, at=kw)
        ivs = fs._intervals(win)
        row = {_head(k, units, k): v for k, v in kw.items()}
        row.update({_head(f"optimal {r.tune}", units, r.tune): float(_scalar(opt.value)),
                    _head(f"predicted {rs.response}", units, rs.response): float(_scalar(opt.predicted)),
                    "optimum status": str(_scalar(opt.status)),
                    _head(f"feasible {r.tune} window", units, r.tune): "; ".join(f"{fmt(a)} – {fmt(b)}" for a, b in ivs) or "none",
                    "window status": str(_scalar(win.status))})
        rows.append(row)
    return table(pd.DataFrame(rows), table_id="optimum",
                 caption=f"Optimal {r.tune} (rs.optimum) and feasible window (rs.window)")


def window_across_table(rs, r, target, units) -> str:
    """The tuned factor's window and optimum at seven levels of the solve factor (rs.window, rs.optimum)."""
    df = fs.window_across(rs, r, target)
    out = pd.DataFrame({
        _head(r.solve, units, r.solve): df[r.solve],
        _head(f"feasible {r.tune} window", units, r.tune): [
            "; ".join(f"{fmt(a)} – {fmt(b)}" for a, b in w) or "none" for w in df["window"]],
        "window status": df["window_status"],
        _head(f"optimal {r.tune}", units, r.tune): df["optimum"],
        _head(f"predicted {rs.response}", units, rs.response): df["predicted"],
        "optimum status": df["optimum_status"]})
    rest = ", ".join(_q(f, fs.centre(rs, f), units) for f in r.others)
    return table(out, table_id="window-across",
                 caption=f"Feasible {r.tune} window and optimum at levels of {r.solve} over its range"
                         + (f" ({rest})" if rest else ""))
