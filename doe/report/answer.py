"""The headline: which surrogate answers, its limit at the nominal point, its verdicts and its accuracy.

The first screen (the answer, its safe value, its verification, the answer table)
and the sentences that qualify the headline limit everywhere on the page.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from doe.report import conditions as cond
from doe.report import fig_surface as fs
from doe.report.html import esc, fmt
from doe.report.inputs import StudyFolder
from doe.report.labels import display
from doe.report.words import _cap, _pct, _q, _scalar, _sig, _u, _unit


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


def _status_words(status: str, res) -> str:
    """The limit's reason, with the status's plain meaning (surrogate.STATUS_TEXT) when it differs."""
    reason = str(_scalar(res.reason))
    try:
        from surrogate import STATUS_TEXT
    except ImportError:  # pragma: no cover
        return reason
    meaning = STATUS_TEXT.get(status)
    return reason if not meaning or meaning in reason else f"{reason}; {status} means {meaning}"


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
