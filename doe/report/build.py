"""Assemble the report's sections from a loaded :class:`~doe.report.inputs.StudyFolder`."""

from __future__ import annotations

import functools
import itertools
import math
from datetime import datetime, timezone

import numpy as np
import pandas as pd

from doe.report import conditions as cond
from doe.report import fig_diagnostics as fd
from doe.report import fig_surface as fs
from doe.report._style import pretty_unit
from doe.report.html import Page, esc, fmt, p, table
from doe.report.inputs import ReportError, StudyFolder  # noqa: F401 - ReportError: the report's error, named here
from doe.report.labels import display, warning_title
from surrogate.quantiles import t_ppf

#: significance level of the Pareto chart's line and of the ANOVA reading
ALPHA = 0.05

#: what each group of figures is drawn from (folder-relative names or glob patterns): a figure
#: is drawn again only when one of its group's files, the code or its name changes
FIT_INPUTS = ("study.json", "design.csv", "results.csv", "validation.csv", "limit_check.csv", "limits.csv",
              "refine.csv", "surrogate*.json")
TRACE_INPUTS = ("study.json", "design.csv", "results.csv", "surrogate*.json", "traces/*")
TORQUE_INPUTS = ("torques.csv",)


def figure_key(sf: StudyFolder, name: str, inputs: tuple[str, ...]) -> str:
    """Content key of figure ``name`` drawn from the files ``inputs`` of ``sf``'s folder, and the code.

    Each name or glob pattern of ``inputs`` is hashed by the bytes of the files
    it names (a missing file hashes as missing), with their names.
    """
    from doe.folder.manifest import code_version, content_key

    parts: list = []
    for pat in inputs:
        if any(c in pat for c in "*?["):
            for f in sorted(sf.path.glob(pat)):
                if f.is_file():
                    parts.extend((f.relative_to(sf.path).as_posix(), f))
        else:
            parts.extend((pat, sf.path / pat))
    return content_key("figure", name, code_version(), *parts)


def _unit(units: dict, name: str) -> str:
    """`` unit`` of ``name`` as plain text (for table headers, captions, titles: escaped where they are put)."""
    u = units.get(name, "")
    return f" {pretty_unit(u)}" if u and u not in ("-", "1") else ""


def _head(text: str, units: dict, name: str) -> str:
    """A table header: ``text`` and the unit of ``name`` in brackets (``mass [kg]``; "predicted N" read as a count)."""
    u = _unit(units, name).strip()
    return f"{text} [{u}]" if u else text


def _unit_headers(df: pd.DataFrame, units: dict) -> pd.DataFrame:
    """``df`` with every factor or response column that has a unit headed ``name [unit]`` (CSV names kept)."""
    return df.rename(columns={c: _head(c, units, c) for c in df.columns if isinstance(c, str) and c in units})


def _u(units: dict, name: str) -> str:
    """`` unit`` of ``name`` as HTML, for prose."""
    return esc(_unit(units, name))


def _words(name: str) -> str:
    """A factor or response name as words, as HTML: the model's declared label, as the figures show it
    (:func:`doe.report.labels.display`), else ``motion_time`` -> ``motion time``."""
    return esc(display(name))


def _q(name: str, value: float, units: dict) -> str:
    """``name = value unit`` for prose, as HTML."""
    return f"{_words(name)} = {prose(value)}{_u(units, name)}"


def prose(v) -> str:
    """A number in the summary's sentences: 3 significant digits (the tables give 6)."""
    if isinstance(v, (int, np.integer)) and not isinstance(v, bool):
        return str(int(v))
    v = float(v)
    return "–" if math.isnan(v) else f"{v:.3g}"


def _capital(name: str) -> str:
    """``motion_time`` -> ``Motion time``, as plain text."""
    n = display(name)
    return n[:1].upper() + n[1:]


def _cap(name: str) -> str:
    """``motion_time`` -> ``Motion time``, as HTML."""
    return esc(_capital(name))


def _scalar(x):
    a = np.asarray(x)
    return a.item() if a.ndim == 0 else a.ravel()[0]


def response_units(sf: StudyFolder) -> dict[str, str]:
    """Units of factors and responses: from the surrogates, the study, then the model's registry."""
    units = dict(sf.factor_units)
    model = sf.study.get("model")
    if model:
        try:
            from sim_backend import registry

            b = registry.get_backend(model)
            units = {**dict(b.responses), **{k: v.unit for k, v in b.parameters.items()}, **units}
        except Exception:  # noqa: BLE001 - units are a courtesy; the numbers do not depend on them
            pass
    for rs in sf.surrogates.values():
        units.update({k: v for k, v in rs.units.items() if v})
    return units


# -- summary ---------------------------------------------------------------
def inadequate(rs) -> str:
    """The surrogate's "NOT adequate" verdict (its validation), or "" when adequate or unjudged."""
    ad = rs.adequacy if rs is not None else None
    if isinstance(ad, dict):
        return "" if ad.get("adequate") in (None, True) else f"NOT adequate: {ad.get('note', '')}".rstrip(": ")
    text = str(ad or "")
    return text if text.startswith("NOT adequate") else ""


def _warning_line(rs, what: str) -> str:
    """One line for a figure or a banner: ``Warning: <what> is NOT adequate (<reasons>)``."""
    bad = inadequate(rs)
    if not bad:
        return ""
    reasons = bad.split(":", 1)[1].strip() if ":" in bad else ""
    return f"Warning: {what} is NOT adequate" + (f" ({reasons})" if reasons else "")


def limit_accuracy(sf: StudyFolder) -> dict | None:
    """The headline limit's error against the simulator, measured where it never trained.

    From ``limits.csv`` for a refined folder (None when it holds no grid point: the
    folder's ``limit_check.csv`` checks the paper's quadratic, not the headline), else from
    ``limit_check.csv``:
    ``max``, ``median`` (relative errors), ``n`` (points), ``file``, and for a
    refined folder ``tolerance``, ``stop`` (refine.csv's last row) and ``reached``.
    """
    if sf.refined is not None and sf.limits is not None and len(sf.limits):
        err = sf.limits["rel_error"].to_numpy(float)
        out = {"max": float(np.max(err)), "median": float(np.median(err)), "n": len(err),
               "file": "limits.csv"}
        tol = (sf.study.get("refine") or {}).get("tolerance")
        stop = (str(sf.refine_rounds["stop"].iloc[-1])
                if sf.refine_rounds is not None and len(sf.refine_rounds) else "")
        out.update(tolerance=None if tol is None else float(tol), stop=stop,
                   reached=stop == "tolerance")
        return out
    if sf.refined is not None:
        # limit_check.csv of a refined folder checks the paper's quadratic, not the headline
        return None
    lc = sf.limit_check
    if lc is not None and len(lc) and {"error", "true_limit"} <= set(lc.columns):
        return {**_relative(lc), "file": "limit_check.csv"}
    return None


def _relative(lc: pd.DataFrame) -> dict:
    """max/median |surrogate - simulator| / |simulator| of a limit_check table (NaN pairs: 0)."""
    t = lc["true_limit"].to_numpy(float)
    e = lc["error"].to_numpy(float)
    s = lc["surrogate_limit"].to_numpy(float) if "surrogate_limit" in lc.columns else t + e
    both = np.isnan(s) & np.isnan(t)
    with np.errstate(invalid="ignore", divide="ignore"):
        rel = np.where(both, 0.0, np.abs(e) / np.abs(t))
    rel = np.where(np.isnan(rel), np.inf, rel)
    return {"max": float(np.max(rel)), "median": float(np.median(rel)), "n": len(rel)}


def _pct(x: float) -> str:
    return "–" if not math.isfinite(x) else f"{100 * x:.2g} %"


def headline_accuracy(sf: StudyFolder) -> str:
    """The sentence beside the headline limit: the simulator-measured error, and the tolerance."""
    acc = limit_accuracy(sf)
    if acc is None:
        return ""
    grid = "grid points" if acc["file"] == "limits.csv" else "point(s)"
    s = (f' <span id="summary-accuracy">Within <b>{_pct(acc["max"])}</b> of the simulator on '
         f'{acc["n"]} {grid} it never trained on</span> (median {_pct(acc["median"])}; '
         f'{acc["file"]}).')
    if acc.get("tolerance") is not None and not acc.get("reached"):
        s += (f' <span class="warn" id="summary-tolerance"><b>The tolerance of '
              f'{_pct(acc["tolerance"])} was NOT reached</b>: refinement stopped at the '
              f'{esc(acc.get("stop") or "budget")}; the limit may be off by the error stated.</span>')
    elif acc.get("tolerance") is not None:
        s += f' The refinement tolerance of {_pct(acc["tolerance"])} was reached.'
    return s


def verification_sentence(lim) -> str:
    """The headline's verification statement: green when verified, red and bold when not."""
    note = str(lim.verification_note)
    if str(lim.verification) == "verified":
        return f' <span class="ok" id="summary-verification" style="color:#1a7f37">{esc(note[:1].upper() + note[1:])}.</span>'
    return (f' <span class="warn" id="summary-verification" style="color:#b42318"><b>'
            f'{esc(note[:1].upper() + note[1:])}.</b></span>')


def headline_surrogate(sf: StudyFolder):
    """The surrogate behind the headline: the refined one when the folder has it."""
    return sf.refined if sf.refined is not None else sf.surrogate


def _sig(x: float, digits: int = 3) -> str:
    """``x`` to ``digits`` significant digits, or "none" (no limit)."""
    return "none" if not math.isfinite(x) else f"{x:.{digits}g}"


def answer_table(head, r, target: float, units: dict) -> str:
    """The answer at a glance: nominal and safe limit over the other factors (3 significant digits).

    Columns: five levels of the first other factor (its design range); rows: three of the
    second (low, centre, high), any further factor at its centre. From the headline
    surrogate itself, as ``doe limit`` answers.
    """
    others = [f for f in head.factors if f != r.solve]
    if not others:
        return ""
    cols = others[0]
    rows_f = others[1] if len(others) > 1 else None
    lo, hi = head.coding[cols]
    cvals = np.linspace(lo, hi, 5)
    rvals = (np.linspace(*head.coding[rows_f], 3) if rows_f else [None])
    body = []
    for rv in rvals:
        at = {f: fs.centre(head, f) for f in others[2:]}
        if rows_f:
            at[rows_f] = float(rv)
        at[cols] = cvals
        lim = head.limit(r.solve, target=target, side=r.side, at=at)
        v, sf_ = np.atleast_1d(np.asarray(lim.value, float)), np.atleast_1d(np.asarray(lim.safe, float))
        cells = "".join(
            f'<td class="num"><b>{_sig(a)}</b>' + (f' <span class="safe">/ {_sig(b)}</span>' if np.isfinite(b) else "")
            + "</td>" for a, b in zip(v, sf_))
        head_cell = f'<th class="text">{esc(display(rows_f))} {fmt(float(rv))}{_u(units, rows_f)}</th>' if rows_f else '<th class="text"></th>'
        body.append(f"<tr>{head_cell}{cells}</tr>")
    hdr = "".join(f'<th class="num">{fmt(float(c))}</th>' for c in cvals)
    u = _unit(units, r.solve).strip()
    return (f'<div class="tablebox"><table id="answer-table"><caption>{_cap(r.solve)} limit [{esc(u or "-")}]: '
            f"nominal <b>bold</b> / safe, over {esc(display(cols))}{_u(units, cols)} (columns)"
            + (f" and {esc(display(rows_f))} (rows)" if rows_f else "")
            + (f", {', '.join(esc(display(f)) for f in others[2:])} at the centre" if len(others) > 2 else "")
            + f"; keeps the predicted {esc(display(head.response))} at or below {fmt(target)}"
              f"{_u(units, head.response)}.</caption>"
            f'<thead><tr><th class="text"></th>{hdr}</tr></thead><tbody>{"".join(body)}</tbody></table></div>')


def answer_block(sf: StudyFolder, units: dict) -> str:
    """The first screen: the limit at the nominal point, its safe value and verification, the answer table."""
    head = headline_surrogate(sf)
    target = sf.target
    none = cond.no_question(sf)
    if none:  # the first screen says so, in the conditions' words
        return (f'<div class="answer" id="answer"><h2>Answer</h2><p id="answer-no-question">'
                f'{esc(none[:1].upper() + none[1:])}.</p><p class="conditions-sentence" id="conditions-sentence">'
                f"{cond.conditions_sentence(sf)}</p></div>")
    if head is None or not sf.solve_for or not np.isfinite(target):
        return ""
    r = fs.roles(head.factors, sf.solve_for, sf.side, sf.tune)
    if not r.solve:
        return ""
    fixed = {f: fs.centre(head, f) for f in head.factors if f != r.solve}
    lim = head.limit(r.solve, target=target, side=r.side, at=fixed)
    v, safe = float(_scalar(lim.value)), float(_scalar(lim.safe))
    where = ", ".join(_q(f, x, units) for f, x in fixed.items())
    u = _u(units, r.solve)
    line = (f'<p class="answer-line">{_cap(r.solve)} limit at {where}: '
            f'<b class="big"><span id="answer-limit">{_sig(v, 4)}</span>{u}</b>'
            + (f'; safe <b class="big"><span id="answer-safe">{_sig(safe, 4)}</span>{u}</b>'
               if np.isfinite(safe) else "; no safe limit (never checked against the simulator)")
            + f" ({esc(_status_words(str(_scalar(lim.status)), lim))}).</p>")
    ok = str(lim.verification) == "verified"
    note = str(lim.verification_note)
    ver = (f'<p class="{"ok" if ok else "warn"}" id="answer-verification" '
           f'style="color:{"#1a7f37" if ok else "#b42318"}">'
           + ("" if ok else "<b>") + esc(note[:1].upper() + note[1:]) + ("" if ok else "</b>") + "</p>")
    return (f'<div class="answer" id="answer"><h2>Answer</h2>{line}{ver}'
            f"{answer_table(head, r, target, units)}"
            f'<p class="conditions-sentence" id="conditions-sentence">{cond.conditions_sentence(sf)}</p></div>')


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
                f"{_words(r.tune)} keeping it at or below {prose(target)}{_u(units, rs.response)}: {wtxt}"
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


def _status_words(status: str, res) -> str:
    """The limit's reason, with the status's plain meaning (surrogate.STATUS_TEXT) when it differs."""
    reason = str(_scalar(res.reason))
    try:
        from surrogate import STATUS_TEXT
    except ImportError:  # pragma: no cover
        return reason
    meaning = STATUS_TEXT.get(status)
    return reason if not meaning or meaning in reason else f"{reason}; {status} means {meaning}"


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


def _adequacy_text(adequacy) -> str:
    if adequacy is None:
        return ""
    if isinstance(adequacy, str):
        return esc(adequacy)
    if isinstance(adequacy, dict):
        ok = adequacy.get("adequate")
        note = adequacy.get("note") or adequacy.get("message") or adequacy.get("reason") or ""
        cls = "" if ok in (None, True) else ' class="warn"'
        verdict = "" if ok is None else ("The quadratic is adequate. " if ok else "The quadratic is NOT adequate. ")
        return f"<span{cls}>{esc(verdict + str(note))}</span>"
    ok = getattr(adequacy, "adequate", None)
    note = getattr(adequacy, "note", "") or getattr(adequacy, "reason", "")
    return _adequacy_text({"adequate": ok, "note": note})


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


# -- sections --------------------------------------------------------------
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


def paper_section(page: Page, sf: StudyFolder, units: dict) -> None:
    """The paper's method: its quadratic (surrogate_quadratic.json), its Fig. 11 and its error against the simulator."""
    rs, target = sf.surrogate, sf.target
    r = fs.roles(rs.factors, sf.solve_for, sf.side, sf.tune)
    if not (r.solve and r.sweep and np.isfinite(target)):
        return
    sec = page.section("paper", "The paper's method: a quadratic on the design runs")
    acc = _relative(sf.limit_check) if sf.limit_check is not None and len(sf.limit_check) else None
    err = (f" Against the simulator's own first crossing at the {acc['n']} points of limit_check.csv its "
           f"limit is off by up to {_pct(acc['max'])} (median {_pct(acc['median'])})." if acc else "")
    sec.parts.append(p(
        f"The paper fits a quadratic response surface to the design runs and inverts it for the "
        f"{display(r.solve)} limit (surrogate_quadratic.json). It is kept here for comparison only: "
        f"the answer above comes from the refined surrogate.{err}"))
    warning = _warning_line(rs, "the paper's quadratic")

    def curves():
        fig = fs.limit_curves(rs, sf.design, r, target)
        if warning:
            warning_title(fig, warning)
        return fig

    page.figure(sec, "paper_limit_vs_" + r.sweep, curves,
                (f"{warning}. " if warning else "")
                + f"The paper's quadratic: {'largest' if r.side == 'upper' else 'smallest'} {display(r.solve)} "
                  f"keeping the predicted {display(rs.response)} at or below {fmt(target)}{_unit(units, rs.response)} "
                  f"against {display(r.sweep)} (paper Fig. 11).",
                key=figure_key(sf, "paper_limit_vs_" + r.sweep, FIT_INPUTS))
    if sf.limit_check is not None and len(sf.limit_check):
        lc = sf.limit_check.copy()
        lc = lc.rename(columns=_limit_headers(lc, rs.factors, r.solve, units))
        sec.parts.append(table(lc, table_id="paper-limit-check", scroll=True,
                               caption="limit_check.csv: the paper's quadratic's limit against the simulator's"))
    sec.parts.append("<h3>The quadratic's fit</h3>")
    sec.parts.append(cond.fit_stats_table(dict(rs.stats), rs.response_unit, table_id="paper-fit-stats"))
    if rs.validation:
        sec.parts.append(cond.validation_table(dict(rs.validation), rs.response_unit, table_id="paper-validation"))
    head = headline_surrogate(sf)
    if not head.supports["closed_form"]:  # else the diagnostics section shows a quadratic's already
        least_squares_diagnostics(page, sec, sf, rs, dict(rs.stats), units)


def refined_section(page: Page, sf: StudyFolder, units: dict) -> None:
    """The refined limit on its check grid: nominal and conservative, against the simulator."""
    from doe.report import fig_refine

    rs = sf.refined
    solve = sf.solve_for
    others = [f for f in rs.factors if f != solve]
    sec = page.section("refined", f"Refined {display(solve)} limit against the simulator")
    conf = (sf.study.get("refine") or {}).get("confidence")
    acc = limit_accuracy(sf)
    largest = (_pct(acc["max"]) if acc is not None and acc["file"] == "limits.csv"
               else "– (limits.csv holds no grid points)")
    sec.parts.append(p(
        f"The headline surrogate ({rs.kind}) was refined with simulations on its predicted "
        f"{sf.target:g}{_u(units, rs.response)} contour until its limit agreed with the simulator's "
        f"own first-crossing limit on a grid of {', '.join(display(o) for o in others)} it "
        f"never trained on (refine.csv; limits.csv). Largest error there: {largest}. The "
        "conservative limit keeps the one-sided prediction bound"
        + (f" at {100 * float(conf):g} %" if conf else "") + " under the target."))
    warning = _warning_line(rs, "the refined surrogate")
    if warning:
        sec.parts.append(f'<p class="warn limit-warning"><b>{esc(warning)}</b>.</p>')
    if others:
        page.figure(sec, "limit_nominal_conservative",
                    functools.partial(fig_refine.nominal_vs_conservative, sf.limits, others, solve, units,
                                      None if conf is None else float(conf), warning),
                    (f"{warning}. " if warning else "")
                    + f"Refined {solve} limit on its check grid: nominal (solid), conservative (dashed) "
                      "and the simulator's own limit (crosses), from limits.csv.",
                    key=figure_key(sf, "limit_nominal_conservative", FIT_INPUTS))
    lim = sf.limits.copy()
    lim["rel_error"] = [_pct(x) for x in lim["rel_error"]]
    lim = lim.rename(columns=_limit_headers(lim, rs.factors, solve, units))
    sec.parts.append(table(lim, table_id="limits",
                           caption="limits.csv (columns nominal_limit, conservative_limit, simulator_limit, "
                                   "rel_error, ...): the nominal and conservative limit, their statuses, "
                                   "the simulator's limit, the relative error and whether the simulator "
                                   "confirmed the limit within the tolerance"))
    if sf.refine_rounds is not None:
        sec.parts.append(table(sf.refine_rounds, table_id="refine-rounds", scroll=True,
                               caption="refine.csv: one row per refinement round"))


def _limit_headers(df: pd.DataFrame, factors, solve: str, units: dict) -> dict:
    """limits.csv / limit_check.csv column -> header in words with its unit (the file's names go in the caption).

    Factor columns and ``*_limit`` / ``error`` (a difference of limits) carry
    their factor's unit; ``rel_error`` is a fraction, shown as a percentage.
    """
    out = {}
    for c in df.columns:
        if c in factors:
            out[c] = _head(c, units, c)
        elif c.endswith("_limit") or c == "error":
            out[c] = _head(c.replace("_", " "), units, solve)
        elif c == "rel_error":
            out[c] = "relative error"
        else:
            out[c] = c.replace("_", " ")
    return out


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


def diagnostics_section(page: Page, sf: StudyFolder, units: dict, rs=None) -> None:
    """The fit diagnostics of ``rs``, the headline surrogate (the paper's quadratic has its own section)."""
    rs = headline_surrogate(sf) if rs is None else rs
    sec = page.section("diagnostics", "Fit diagnostics" + (f" of the headline surrogate ({rs.kind})"
                                                           if sf.refined is not None else ""))
    st = dict(rs.stats)
    sec.parts.append(cond.fit_stats_table(st, rs.response_unit))
    adequacy = _adequacy_text(rs.adequacy)
    if adequacy:
        sec.parts.append(f"<p>{adequacy}</p>")
    page.figure(sec, "predicted_vs_simulated",
                functools.partial(fd.predicted_vs_simulated, rs, sf.results, sf.validation, sf.target),
                "Surrogate prediction against the simulator for the design runs and the held-out validation runs.",
                key=figure_key(sf, "predicted_vs_simulated", FIT_INPUTS))
    page.figure(sec, "residuals_vs_fitted", functools.partial(fd.residuals_vs_fitted, rs, sf.results),
                "Residuals of the design runs against the fitted values.",
                key=figure_key(sf, "residuals_vs_fitted", FIT_INPUTS))
    if rs.supports["closed_form"]:  # a polynomial: its coefficients, ANOVA and residual plots
        least_squares_diagnostics(page, sec, sf, rs, st, units)
    else:
        sec.parts.append(p(f"The {rs.kind} surrogate has no coefficients: the least-squares "
                           "diagnostics (studentized residuals, Pareto chart, coefficient, ANOVA and canonical "
                           "tables) do not apply to it; the validation and the limit check below do."))
    if rs.validation:
        sec.parts.append("<h3>Validation on held-out runs</h3>")
        sec.parts.append(cond.validation_table(dict(rs.validation), rs.response_unit))
    if sf.limit_check is not None and sf.refined is None:  # a refined folder's checks the paper's quadratic
        sec.parts.append("<h3>Surrogate limit against the simulator</h3>")
        chk = sf.limit_check.rename(columns=_limit_headers(sf.limit_check, rs.factors, sf.solve_for, units))
        sec.parts.append(table(chk, table_id="limit-check",
                               caption=f"{sf.solve_for} limit found by root-finding on the simulator against the "
                                       "surrogate's (limit_check.csv, columns true_limit, surrogate_limit, error, "
                                       "...; error = surrogate − true)"))


def least_squares_diagnostics(page: Page, sec, sf: StudyFolder, rs, st: dict, units: dict) -> None:
    """The diagnostics of a fitted polynomial (the quadratic kind): residual plots, effects and its tables."""
    try:
        page.figure(sec, "normal_probability", functools.partial(fd.normal_probability, rs),
                    "Normal probability plot of the studentized residuals.",
                    key=figure_key(sf, "normal_probability", FIT_INPUTS))
    except KeyError:
        pass
    coefs = rs.coefficients
    tcol = fd.column(coefs, "t", "t value", "t_value", "tvalue", "t_stat")
    eff = pd.DataFrame({"term": [str(i) for i in coefs.index], "t": coefs[tcol].to_numpy(float)})
    eff = eff[eff["term"].str.lower() != "intercept"]
    df_resid = _stat(st, "df_resid", "df_residual", "dof_resid", default=None)
    if df_resid is None:
        df_resid = len(sf.done) - len(coefs)
    t_crit = float(t_ppf(1 - ALPHA / 2, df_resid))
    page.figure(sec, "pareto_effects", functools.partial(fd.pareto, eff, t_crit, ALPHA),
                f"Pareto chart of standardised effects; terms beyond the line are significant at α = {ALPHA:g} "
                f"({int(df_resid)} residual degrees of freedom).",
                key=figure_key(sf, "pareto_effects", FIT_INPUTS))
    sec.parts.append("<h3>Coefficients in coded units</h3>")
    ru = _unit(units, rs.response).strip()
    in_unit = (f"; coef, std_err, ci_low and ci_high in {ru}" if ru and not rs.transform
               else "")
    sec.parts.append(table(cond.denoise_frame(coefs), table_id="coefficients", index=True,
                           caption=f"Coefficients of the quadratic in coded units (-1 = low, +1 = high){in_unit}"))
    nat = rs.natural_coefficients
    if nat is not None:
        nat = cond.denoise_frame(nat)
        tu = cond.term_units(rs)
        if len(tu) == len(nat) and list(nat.index) == list(rs.terms):
            nat = nat.assign(unit=tu)
        sec.parts.append("<h3>Coefficients in natural units</h3>")
        sec.parts.append(table(nat, table_id="natural-coefficients", index=True,
                               caption="Coefficients of the quadratic in natural units"
                                       + ("; unit: of coef, std_err, ci_low and ci_high" if "unit" in nat else "")))
    sec.parts.append("<h3>Analysis of variance</h3>")
    sec.parts.append(table(cond.denoise_frame(rs.anova), table_id="anova", index=True, caption="ANOVA of the fitted quadratic"))
    note = _stat(st, "lack_of_fit_note", default="")
    if note:
        sec.parts.append(p(str(note)))
    sec.parts.append("<h3>Canonical analysis</h3>")
    sec.parts.append(cond.canonical_html(rs.canonical, rs.factors, units))
    from doe.report.sections_rsm import rsm_tables

    rsm_tables(sec, rs, units)  # sequential ANOVA; steepest paths when the optimum is on the edge


#: what each workspace map shows (doe.report.fig_workspace draws them)
WORKSPACE_CAPTIONS = {
    "workspace_top": "top view at the task height: the HOBM's singularity margin |sin φ2| (colour; dashed "
                     "where it falls to the threshold), the LWR's reach (blue), the cooperative workspace both "
                     "reach (dotted, white outline), the payload path with its smallest HOBM and LWR margins, and "
                     "the best column placement with the HOBM's reach from there.",
    "workspace_side": "side view through the HOBM column towards the LWR (s: signed distance from the column): "
                      "the HOBM's margin, the LWR's reach and the cooperative workspace against height.",
}


def workspace_section(page: Page, sf: StudyFolder) -> None:
    import base64

    sec = page.section("workspace", "Cooperative workspace")
    w = sf.workspace
    if w is not None:
        def where(t, xyz):
            return "" if t is None else f"t = {t:.3f} s at [{', '.join(f'{v:.3f}' for v in xyz)}] m"

        pl = w["placement"]
        rows = [
            ("HOBM smallest |sin φ2|", w["hobm_min_margin"], where(w["hobm_min_time"], w["hobm_min_xyz"]),
             w["hobm_threshold"]),
            ("LWR smallest inverse condition number", w["lwr_min_margin"],
             where(w["lwr_min_time"], w["lwr_min_xyz"] or []), w["lwr_threshold"]),
            ("flagged segments", len(w["segments"]),
             "; ".join(f"{g['machine']} {g['kind']} t = {g['t_start']:.3f} to {g['t_end']:.3f} s"
                       for g in w["segments"]), ""),
            ("cooperative area at the task height [m²]", w["cooperative_area"], f"z = {w['z']:.3f} m", ""),
            (f"best column placement ({pl['objective']})", pl["best_value"],
             f"column [{', '.join(f'{v:.3f}' for v in pl['best_base'])}] m, gain "
             f"{'–' if pl['gain'] is None else format(pl['gain'], '+.3f')} over "
             f"[{', '.join(f'{v:.3f}' for v in pl['naive_base'])}] m", ""),
        ]
        sec.parts.append(table(pd.DataFrame(rows, columns=["quantity", "value", "where", "threshold"]),
                               table_id="workspace-margins",
                               caption="Singularity margins along the path (workspace/workspace.json)"))
    for img in sf.workspace_images:
        b64 = base64.b64encode(img.read_bytes()).decode("ascii")
        sec.parts.append(f'<figure><img alt="{esc(img.stem)}" src="data:image/png;base64,{b64}">'
                         f"<figcaption><b>{esc(img.stem)}</b> (workspace/{esc(img.name)})"
                         + (f": {esc(WORKSPACE_CAPTIONS[img.stem])}" if img.stem in WORKSPACE_CAPTIONS else "")
                         + "</figcaption></figure>")


def campaign_section(page: Page, sf: StudyFolder, units: dict) -> None:
    sec = page.section("campaign", "The campaign")
    res, des = sf.results, sf.design
    nf = len(sf.failed)
    sec.parts.append(p(f"{len(res)} design runs: {len(res) - nf} done, {nf} failed."))
    if nf:
        sec.parts.append("<h3>Failed runs</h3>")
        fcols = ["run_id", *[f for f in sf.factor_names if f in res.columns], "reason"]
        sec.parts.append(table(_unit_headers(sf.failed[fcols], units), table_id="failures", caption="Runs that failed and why"))
    coded = [c for c in des.columns if c.endswith("_coded")]
    merged = des[["run_id", *[f for f in sf.factor_names if f in des.columns], *coded]].merge(
        res.drop(columns=[c for c in sf.factor_names if c in res.columns]), on="run_id", how="left")
    merged["status"] = merged["status"].fillna("not run")
    merged["reason"] = merged["reason"].fillna("")
    sec.parts.append("<h3>Design and results</h3>")
    sec.parts.append(table(_unit_headers(merged, units), table_id="design-results", scroll=True,
                           row_class=lambda r: "failed" if r["status"] != "done" else "",
                           caption="Each design run (design.csv) with its status and responses (results.csv)"))
    if sf.validation is not None:
        sec.parts.append("<h3>Validation runs</h3>")
        sec.parts.append(table(_unit_headers(sf.validation, units), table_id="validation-runs", scroll=True,
                               row_class=lambda r: "failed" if r["status"] != "done" else "",
                               caption="Seeded Latin-hypercube validation runs (validation.csv)"))
    if sf.timings:
        t = sf.timings
        rows = [{"phase": k, "seconds": float(v)} for k, v in dict(t.get("phases", {})).items()]
        sec.parts.append("<h3>Timings</h3>")
        th = t.get("study_hash")
        if th and sf.study_hash and th != sf.study_hash:
            sec.parts.append('<p class="warn">timings.json belongs to another version of the study '
                             "(its study_hash differs from study.json's).</p>")
        if rows:
            left_out = "report" not in dict(t.get("phases", {}))
            cap = "Seconds per phase (timings.json)"
            if left_out:
                # the page is drawn from the timings.json written just before it: its own phase is not
                # there yet, so this total is short of the terminal's by the report's time
                cap += ("; written just before this page was drawn, so it leaves out the report's own "
                        "phase, and total [s] below is short of the run's by it (timings.json in the "
                        "folder holds the whole run)")
            sec.parts.append(table(pd.DataFrame(rows), table_id="timings", caption=cap))
        notes = [str(n) for n in t.get("notes", []) if n]
        if notes:
            sec.parts.append("<ul>" + "".join(f"<li>{esc(n)}</li>" for n in notes) + "</ul>")
        other = {k: v for k, v in t.items() if k != "phases" and not isinstance(v, (dict, list))}
        if other:
            # timings.json's "total" is the invocation's wall time in seconds
            shown = ["total [s]" if k == "total" else k for k in other]
            sec.parts.append(table(pd.DataFrame({"quantity": shown, "value": list(other.values())}),
                                   table_id="timings-counts", caption="Work done in this invocation (timings.json)"))


def render(sf: StudyFolder, drawn: list | None = None, reuse=None, keys: dict | None = None,
           progress=None) -> str:
    """The report page of ``sf``; the names of the figures on it are appended to ``drawn``.

    ``reuse(name, key)`` gives the PNG bytes of a figure still current under
    its :func:`figure_key` (it is then not drawn again, its files are kept);
    ``keys`` receives each keyed figure's key; ``progress`` is told each part of
    the page drawn (:class:`~doe.summary.ProgressEvent` of phase ``"report"``).
    """
    from doe.summary import PhaseProgress

    units = response_units(sf)
    page = Page(title=f"hobm-doe report: {sf.name}", figures_dir=sf.path / "figures", reuse=reuse)

    def intro() -> None:
        meta = f'<p class="meta">Results folder {esc(str(sf.path.resolve()))}; rendered ' \
               f'{datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")}.</p>'
        desc = p(sf.description) if sf.description else ""
        conditions = (f'<details class="conditions-fold" id="conditions-fold"><summary>Conditions of the study '
                      f"(model, parameters, factors, design, software)</summary>{cond.conditions_block(sf, units)}"
                      "</details>")
        page.intro = (meta + answer_block(sf, units) + desc + conditions + cond.glossary(sf, folded=True)
                      + summary(sf, units))

    def profiler() -> None:
        from doe.report.profiler import profiler_html

        head = headline_surrogate(sf)
        sec = page.section("prediction-profiler", "Prediction profiler")  # the widget itself is #profiler
        r = fs.roles(head.factors, sf.solve_for, sf.side, sf.tune)
        note = f"Surrogate: {cond.surrogate_text(head)}."
        if sf.refined is not None:
            note += " It is the refined headline surrogate (surrogate.json), as everywhere on this page but in the paper's method."
        sec.parts.append(profiler_html(head, sf.target, r.solve, r.side, sf.design, note=note))

    # the page's parts in order, listed first so that the progress bar knows how many there are
    parts = [intro]
    if sf.has_surface:
        from doe.report.sections_multi import multi_section

        parts += [profiler, lambda: surface_section(page, sf, units, headline_surrogate(sf))]
        if sf.refined is not None and sf.limits is not None and sf.solve_for:
            parts += [lambda: refined_section(page, sf, units), lambda: paper_section(page, sf, units)]
        parts += [lambda: diagnostics_section(page, sf, units),
                  lambda: multi_section(page, sf, units)]  # [[constraints]], [[desirability]]
    from doe.report.sections import model_sections

    # the sections the folder's model declares, in its order
    parts += [functools.partial(section.render, page, sf, units) for section in model_sections(sf)]
    if sf.workspace_images:
        parts.append(lambda: workspace_section(page, sf))
    if sf.results is not None:
        parts.append(lambda: campaign_section(page, sf, units))
    bar = PhaseProgress(progress, "report", len(parts) + 1, unit="steps").start()
    for part in parts:
        part()
        bar.step()
    if drawn is not None:
        drawn.extend(page.figures)
    if keys is not None:
        keys.update(page.keys)
    html = page.render().replace("</body>", cond.readme_appendix(sf) + "</body>", 1)  # waits for the saves
    bar.step()
    return html
