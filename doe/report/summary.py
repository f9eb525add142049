"""The page's Summary list: the headline limit, the best tuned factor, how far to trust the fit, the campaign."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from doe.report import conditions as cond
from doe.report import fig_surface as fs
from doe.report.answer import (_adequacy_text, _relative, _status_words, _warning_line, headline_accuracy,
                               headline_surrogate, inadequate, limit_accuracy, verification_sentence)
from doe.report.html import esc, table
from doe.report.inputs import StudyFolder
from doe.report.words import _cap, _head, _pct, _q, _scalar, _u, _unit, _words, prose


def summary(sf: StudyFolder, units: dict) -> str:
    items: list[str] = []
    rs = sf.surrogate
    target = sf.target
    banner = ""
    if rs is not None:
        r = fs.roles(rs.factors, sf.solve_for, sf.side, sf.tune)
        nominal = {f: fs.centre(rs, f) for f in rs.factors}
        head = headline_surrogate(sf)
        what = (f"the refined {head.kind} surrogate" if sf.refined is not None
                else f"the surrogate ({head.kind})")
        warning = _warning_line(head, what)
        if warning:
            banner = (f'<p class="warn" id="headline-warning" style="border:2px solid #a33;'
                      f'padding:.4em .6em;background:#fdf0f0"><b>{esc(warning)}</b>: the '
                      f"limits below come from it; check them against the simulator before use.</p>")
        if r.solve and np.isfinite(target):
            fixed = {f: nominal[f] for f in rs.factors if f != r.solve}
            lim = head.limit(r.solve, target=target, side=r.side, at=fixed)
            where = ", ".join(_q(f, v, units) for f, v in fixed.items())
            at = f" at the nominal {where}" if where else ""
            st = str(_scalar(lim.status))
            by = f" ({what})" if sf.refined is not None else ""
            if np.isfinite(float(_scalar(lim.value))):
                safe = float(_scalar(lim.safe))
                safe_txt = (f'; safe limit <b><span id="summary-safe">{safe:.4g}</span>{_u(units, r.solve)}</b>'
                            if np.isfinite(safe) else "; no safe limit (never checked against the simulator)")
                items.append(
                    f"<b>{_cap(r.solve)} limit</b>{at}{by}: "
                    f'<b><span id="summary-limit">{float(_scalar(lim.value)):.4g}</span>{_u(units, r.solve)}</b>'
                    f"{safe_txt} keeps the predicted "
                    f"{_words(rs.response)} at or below {prose(target)}{_u(units, rs.response)} "
                    f"(status {cond.status_title(st)}: {esc(_status_words(st, lim))})."
                    + verification_sentence(lim) + headline_accuracy(sf))
            else:
                items.append(f"<b>{_cap(r.solve)} limit</b>{at}{by}: "
                             f'<span class="warn">none</span> ({esc(_status_words(st, lim))}).'
                             + headline_accuracy(sf))
            if sf.refined is not None:
                items.append(methods_table(sf, r, target, units))
        if r.tune and np.isfinite(target):
            # the headline surrogate's answers (the refined one with [refine]); only its limit is
            # checked against the simulator, and the sentence says so
            ofix = {f: nominal[f] for f in rs.factors if f != r.tune}
            opt = head.optimum(r.tune, at=ofix)
            win = head.window(r.tune, target=target, at=ofix)
            ivs = fs._intervals(win)
            wtxt = (" and ".join(f"{prose(a)} to {prose(b)}{_u(units, r.tune)}" for a, b in ivs)
                    if ivs else f"none ({esc(str(_scalar(win.reason)))})")
            items.append(
                f"<b>Best {_words(r.tune)}</b> at the nominal "
                f"{', '.join(_q(f, v, units) for f, v in ofix.items())}: "
                f'<b><span id="summary-best">{prose(float(_scalar(opt.value)))}</span>{_u(units, r.tune)}</b> (predicted '
                f"{prose(float(_scalar(opt.predicted)))}{_u(units, rs.response)}, {esc(str(_scalar(opt.status)))}); "
                f"{_words(r.tune)} keeping it at or below {prose(target)}{_u(units, rs.response)}: "
                f'<span id="summary-window">{wtxt}</span>'
                f" ({what}; the simulator checked its limits, not this optimum and window).")
            items.append(window_range_sentence(head, r, target, units))
        items.append(trust_sentence(sf, units))
    if sf.has_traces and sf.results is not None:
        items.append(oscillation_sentence(sf, units))
    if sf.torques is not None:
        items.append(f"Coupled HOBM-LWR torques along the trajectory: {len(sf.torques)} samples "
                     f"from t = {prose(float(sf.torques['t'].min()))} s to {prose(float(sf.torques['t'].max()))} s "
                     "(section below).")
    if sf.results is not None:
        n, nf = len(sf.results), len(sf.failed)
        msg = f"Campaign: {n} design runs, {n - nf} done, {nf} failed"
        items.append(msg + (" (left out of the fit; reasons in the campaign section)." if nf else "."))
    lis = "".join(f"<li>{i}</li>" for i in items if i)
    return f'<div class="summary" id="summary"><h2>Summary</h2>{banner}<ul>{lis}</ul></div>'


def methods_table(sf: StudyFolder, r, target: float, units: dict) -> str:
    """The paper's method beside the refined one: simulations, error vs simulator, centre limit."""
    rows = []
    centre = {f: fs.centre(sf.surrogate, f) for f in sf.surrogate.factors if f != r.solve}
    n_paper = (0 if sf.results is None else len(sf.results)) + (
        0 if sf.validation is None else len(sf.validation))
    lim_col = _head(f"{r.solve} limit at the centre", units, r.solve)
    paper = _relative(sf.limit_check) if sf.limit_check is not None and len(sf.limit_check) else None
    for label, model, sims, acc in (
            ("the paper's method: quadratic on the design runs", sf.surrogate, n_paper, paper),
            (f"refined {sf.refined.kind} (the headline)", sf.refined,
             int(sf.refine_rounds["simulations"].iloc[-1]) if sf.refine_rounds is not None else None,
             limit_accuracy(sf))):
        lim = model.limit(r.solve, target=target, side=r.side, **centre)
        rows.append({"method": label, "simulations": sims,
                     "max error vs simulator": _pct(acc["max"]) if acc else "–",
                     "median error vs simulator": _pct(acc["median"]) if acc else "–",
                     lim_col: float(_scalar(lim.value)),
                     "status": str(_scalar(lim.status)),
                     "verdict": "NOT adequate" if inadequate(model) else "adequate"})
    return table(pd.DataFrame(rows), table_id="methods",
                 caption="The paper's method and the refined surrogate, side by side. Simulations: "
                         "every run each used (the paper's: design and validation; the refined: those "
                         "plus its refinement runs and the simulator's limits on its check grid). "
                         "Errors: relative limit errors against the simulator's own first-crossing "
                         "limit at points neither trained on (limit_check.csv, limits.csv).")


def _stat(stats_: dict, *names, default=math.nan):
    for n in names:
        if n in stats_ and stats_[n] is not None:
            return stats_[n]
    return default


def trust_sentence(sf: StudyFolder, units: dict) -> str:
    rs = sf.surrogate
    ru = _unit(units, rs.response)
    parts = []
    st = dict(rs.stats)
    parts.append(f"R² = {prose(float(_stat(st, 'r2')))}, adjusted R² = {prose(float(_stat(st, 'adj_r2')))}, "
                 f"predicted R² = {prose(float(_stat(st, 'pred_r2')))}")
    val = dict(rs.validation or {})
    if val:
        parts.append(f"on {val.get('n')} held-out validation runs RMSE {prose(float(val.get('rmse')))}{ru}, "
                     f"maximum error {prose(float(val.get('max_abs_error')))}{ru}")
    lc = sf.limit_check
    if lc is not None and "error" in lc.columns and len(lc):
        err = lc["error"].abs().to_numpy(float)
        parts.append(f"{sf.solve_for} limit against the simulator's own at {len(lc)} point(s): "
                     f"largest error {prose(float(np.nanmax(err)))}{_unit(units, sf.solve_for)}")
    adequacy = rs.adequacy
    ad = _adequacy_text(adequacy)
    who = "the paper's quadratic" if sf.refined is not None else "the surrogate"
    s = f"<b>How far to trust {who}</b>: " + esc("; ".join(parts)) + "."
    if ad:
        s += f" {ad}"
    return s


def oscillation_sentence(sf: StudyFolder, units: dict) -> str:
    done = sf.done
    factors = _varying(sf)
    if not factors or done.empty:
        return ""
    f = factors[0]
    roles = (sf.section("oscillation") or {}).get("roles", {})
    resp = roles.get("after_stop")
    if resp is None or resp not in done.columns:
        return ""
    d = done.sort_values(f)
    best = ""
    overall = roles.get("overall")
    if overall in d.columns:
        # the simulated level with the lowest effort over the whole cycle: the
        # trade-off of the paper, swing after the stop against drag in motion
        b = d.loc[d[overall].idxmin()]
        best = (f" <b>Best {_words(f)}</b> of those simulated: {_q(f, b[f], units)}, "
                f"{_words(overall)} over the whole cycle {prose(float(b[overall]))}{_u(units, overall)} "
                f"(from {prose(float(d[overall].max()))}{_u(units, overall)} at the worst level)"
                + _best_resolution(d, f, overall, units) + ".")
    text = (f"<b>Oscillation after the stop</b>: the peak effort after the stop falls from "
            f"{prose(float(d[resp].iloc[0]))}{_u(units, resp)} at {_q(f, d[f].iloc[0], units)} to "
            f"{prose(float(d[resp].iloc[-1]))}{_u(units, resp)} at {_q(f, d[f].iloc[-1], units)}."
            if d[resp].iloc[-1] <= d[resp].iloc[0] else
            f"<b>Oscillation after the stop</b>: the peak effort after the stop is "
            f"{prose(float(d[resp].iloc[0]))}{_u(units, resp)} at {_q(f, d[f].iloc[0], units)} and "
            f"{prose(float(d[resp].iloc[-1]))}{_u(units, resp)} at {_q(f, d[f].iloc[-1], units)}.")
    return text + best


def _best_resolution(d: pd.DataFrame, f: str, response: str, units: dict) -> str:
    """How well the simulated levels place the best ``f``: the spacing, and the parabola through the best three.

    The best simulated level is only known to the half-spacing of its neighbours; where it
    has a neighbour on each side, the vertex of the parabola through the three is the
    interpolated estimate (the levels are the simulator's, the vertex is not checked).
    """
    g = d.groupby(f, sort=True)[response].min()
    x, y = g.index.to_numpy(float), g.to_numpy(float)
    if len(x) < 2:
        return ""
    i = int(np.argmin(y))
    lo, hi = max(i - 1, 0), min(i + 1, len(x) - 1)
    half = 0.5 * max(x[i] - x[lo], x[hi] - x[i])
    text = f"; the levels place it to ±{prose(half)}{_u(units, f)}"
    if 0 < i < len(x) - 1:
        (x0, x1, x2), (y0, y1, y2) = x[i - 1:i + 2], y[i - 1:i + 2]
        den = (x0 - x1) * (x0 - x2) * (x1 - x2)
        a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / den
        bq = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / den
        if a > 0:
            text += (f", and the parabola through it and its neighbours has its minimum at "
                     f"{_q(f, -bq / (2 * a), units)} (interpolated, not simulated)")
    else:
        text += " (it is at the end of the levels simulated: the best may lie beyond them)"
    return text


def _varying(sf: StudyFolder) -> list[str]:
    res = sf.results
    return [f for f in sf.factor_names if f in res.columns and res[f].nunique() > 1]


def _responses(sf: StudyFolder) -> list[str]:
    skip = {"run_id", "status", "reason", *sf.factor_names}
    res = sf.results
    return [c for c in res.columns if c not in skip and not c.endswith("_coded")
            and pd.api.types.is_numeric_dtype(res[c]) and c not in ("stop_time", "duration", "steps")]


def window_range_sentence(rs, r, target, units) -> str:
    """Where over the solve factor's range the tuned factor has a feasible window (HTML, escaped)."""
    if not r.solve:
        return ""
    spans = fs.window_exists(rs, r, target)
    lo, hi = rs.coding[r.solve]
    rest = ", ".join(_q(f, fs.centre(rs, f), units) for f in r.others)
    at = f" (at the nominal {rest})" if rest else ""
    if not spans:
        where = f"for no {_words(r.solve)} in {prose(lo)} to {prose(hi)}{_u(units, r.solve)}"
    else:
        where = "for " + " and ".join(f"{_words(r.solve)} from {prose(a)} to {prose(b)}{_u(units, r.solve)}"
                                      for a, b in spans)
        where += f" of the design range {prose(lo)} to {prose(hi)}{_u(units, r.solve)}"
    # every piece is HTML already (_cap, _words, _q, _u escape the names and units)
    return (f"<b>{_cap(r.tune)} window across the {_words(r.solve)} range</b>"
            f"{at}: a {_words(r.tune)} keeping the predicted response at or "
            f"below {prose(target)}{_u(units, rs.response)} exists {where}.")
