"""Notebook views: result tables (``to_frame``) and HTML (``_repr_html_``) of surrogates and results.

Every text that comes from the user or a file (factor and response names, units,
statuses, the study hash, verdicts) goes through :func:`html.escape` before it
enters HTML, tables included. The views carry their style inline (no <style> block, no
stylesheet, script or font from outside), so they look the same in any notebook, offline.
"""

from __future__ import annotations

import html
import math
from collections.abc import Mapping

import numpy as np
import pandas as pd

from surrogate.units import display_unit

#: Rows shown by a result's ``_repr_html_`` before it abbreviates the table.
HTML_MAX_ROWS = 20

# Inline CSS only: a notebook shows the HTML inside its own page, so a <style> block would
# restyle the whole notebook and a stylesheet link would fetch from outside (or fail offline).
_STYLE = "border-collapse:collapse;margin:0.3em 0;font-size:12px"
_BOX = ("font-family:system-ui,-apple-system,'Segoe UI',Roboto,sans-serif;font-size:13px;line-height:1.45;"
        "color:#1f2328;background:#ffffff;border:1px solid #d0d7de;border-radius:6px;padding:8px 12px;"
        "margin:4px 0;max-width:56em;overflow-x:auto")
_TITLE = "font-size:14px;font-weight:600;margin-bottom:4px"
_TH = ("text-align:left;padding:2px 12px 2px 0;border-bottom:1px solid #d0d7de;color:#57606a;"
       "font-weight:600;white-space:nowrap")
_TD = "text-align:left;padding:2px 12px 2px 0;border-bottom:1px solid #eaeef2;font-variant-numeric:tabular-nums"
_TD_NUM = _TD.replace("text-align:left", "text-align:right")
_P = "margin:4px 0"
_MUTED = "color:#57606a;font-size:11px"
#: (text colour, background) of the verdict badge: adequate, anything else
_GOOD, _BAD = ("#1a7f37", "#dafbe1"), ("#b42318", "#ffebe9")


def header(name: str, unit: str) -> str:
    """``"limit [m/s^2]"``; the bare name when the unit is empty."""
    return f"{name} [{unit}]" if unit else str(name)


def with_units(df: pd.DataFrame, shown: bool = False) -> pd.DataFrame:
    """A copy of ``df`` whose headers carry the units of ``df.attrs["units"]`` (column -> unit).

    The units as given (what ``to_frame`` users index by), or with ``shown`` as a reader
    sees them (:func:`~surrogate.units.display_unit`), for the HTML views.
    """
    units = dict(df.attrs.get("units") or {})
    out = df.copy()
    out.columns = [header(c, display_unit(units.get(c, "")) if shown else units.get(c, "")) for c in df.columns]
    out.attrs = dict(df.attrs)
    return out


def _flat(v, shape) -> np.ndarray:
    return np.broadcast_to(np.asarray(v), shape).ravel()


def _scalar(res) -> bool:
    return isinstance(res.status, str)


def result_frame(res, units: bool = True) -> pd.DataFrame:
    """The table of :meth:`LimitResult.to_frame` (and of the window and optimum results)."""
    q = res.query
    shape = () if _scalar(res) else np.shape(res.status)
    n = int(np.prod(shape, dtype=int))
    cols: list[tuple[str, np.ndarray, str]] = []  # (name, values, unit)
    solve_unit = q.solve_unit if q is not None else ""
    runit = q.response_unit if q is not None else ""
    if q is not None:
        for f, v in q.at.items():
            cols.append((f, _flat(v, shape).astype(float), q.units.get(f, "")))
        if q.target is not None:
            cols.append(("target", _flat(q.target, shape).astype(float), runit))
    if res.what == "window":
        if _scalar(res):
            k = max(2, len(res.intervals))
            iv = np.full((1, k, 2), np.nan)
            for i, (lo, hi) in enumerate(res.intervals):
                iv[0, i] = lo, hi
        else:
            iv = np.asarray(res.intervals, dtype=float).reshape(n, -1, 2)
        for i in range(iv.shape[1]):
            cols.append((f"low_{i + 1}", iv[:, i, 0], solve_unit))
            cols.append((f"high_{i + 1}", iv[:, i, 1], solve_unit))
        cols.append(("n_intervals", _flat(res.n_intervals, shape).astype(int), ""))
    else:
        what = res.what
        cols.append((what, _flat(res.value, shape).astype(float), solve_unit))
        cols.append(("predicted", _flat(res.predicted, shape).astype(float), runit))
    for f in ("status", "reason", "outcome"):
        cols.append((f, _flat(np.asarray(getattr(res, f), dtype=object), shape), ""))
    if res.what == "limit" and q is not None and q.confidence is not None:
        cols.append(("bound", _flat(res.bound, shape).astype(float), runit))
    if res.what == "limit":
        cols.append(("safe", _flat(res.safe, shape).astype(float), solve_unit))
        cols.append(("verification", np.full(n, str(res.verification), dtype=object), ""))
    # positional construction: a factor named like a result column stays a separate column
    df = pd.DataFrame({i: c[1] for i, c in enumerate(cols)})
    df.columns = [c[0] for c in cols]
    df.attrs["units"] = {c[0]: c[2] for c in cols if c[2]}
    if q is not None:
        df.attrs.update(solve=q.solve, response=q.response, side=q.side, confidence=q.confidence)
    return with_units(df) if units else df


def _fmt(v, digits: int = 6) -> str:
    if v is None:
        return "-"
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return "-" if math.isnan(v) else f"{float(v):.{digits}g}"
    return str(v)


def _rows(rows) -> str:
    """A vertical table of ``(label, value)`` rows, every text escaped."""
    e = html.escape
    body = "".join(f"<tr><th style='{_TH}'>{e(str(k))}</th><td style='{_TD}'>{e(_fmt(v))}</td></tr>"
                   for k, v in rows)
    return f"<table style='{_STYLE}'>{body}</table>"


def _frame_table(df: pd.DataFrame, max_rows: int = HTML_MAX_ROWS) -> str:
    """``df`` as a styled table (headers and cells escaped); beyond ``max_rows`` the first and
    last rows with a line saying how many are left out."""
    e = html.escape
    numeric = [pd.api.types.is_numeric_dtype(df[c]) and not pd.api.types.is_bool_dtype(df[c])
               for c in df.columns]
    head = "".join(f"<th style='{_TH}'>{e(str(c))}</th>" for c in df.columns)

    def row(values) -> str:
        return "<tr>" + "".join(f"<td style='{_TD_NUM if num else _TD}'>{e(_fmt(v))}</td>"
                                for v, num in zip(values, numeric)) + "</tr>"

    rows = list(df.itertuples(index=False, name=None))
    if len(rows) > max_rows:
        half = max_rows // 2
        gap = (f"<tr><td style='{_TD};{_MUTED}' colspan='{len(df.columns)}'>\u2026 {len(rows) - 2 * half} "
               "more rows (to_frame() has them all)</td></tr>")
        body = "".join(map(row, rows[:half])) + gap + "".join(map(row, rows[-half:]))
    else:
        body = "".join(map(row, rows))
    return f"<table style='{_STYLE}'><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _box(title_html: str, inner: str, cls: str) -> str:
    return (f"<div class='{cls}' style=\"{_BOX}\"><div style='{_TITLE}'>{title_html}</div>{inner}</div>")


def result_html(res) -> str:
    """``_repr_html_`` of a limit, window or optimum result."""
    e = html.escape
    q = res.query
    kind = type(res).__name__
    if q is None:
        title = kind
    elif res.what == "optimum":
        title = f"{kind}: {q.solve} minimising {q.response}"
    else:
        side = f", {q.side} side" if q.side else ""
        conf = f", upper {q.confidence:g} prediction bound" if q.confidence is not None else ""
        target = f" {_fmt(q.target)} {display_unit(q.response_unit)}".rstrip() if _scalar(res) else " target"
        title = f"{kind}: {q.solve} for {q.response} \u2264{target}{side}{conf}"
    title_html = e(title)
    cls = "hobm-result"
    frame = with_units(result_frame(res, units=False), shown=True)
    if _scalar(res):
        rows = [(c, frame[c].iloc[0]) for c in frame.columns if c not in ("reason", "outcome")]
        if res.outcome != res.status:
            rows.append(("outcome", res.outcome))
        rows.append(("in plain words", res.reason))
        if res.what == "limit" and res.verification_note:
            rows.append(("check", res.verification_note))
        return _box(title_html, _rows(rows), cls)
    counts = pd.Series(np.asarray(res.status, dtype=object).ravel()).value_counts()
    tally = ", ".join(f"{e(str(s))}: {int(c)}" for s, c in counts.items())
    keep = [c for c in frame.columns if c not in ("reason", "outcome")]
    return _box(title_html, f"<p style='{_P}'>{frame.shape[0]} query points, shape "
                f"{e(str(np.shape(res.status)))}; status {tally}</p>{_frame_table(frame[keep])}", cls)


def surrogate_html(rs) -> str:
    """``_repr_html_`` of a surrogate: kind, factors, response, statistics, verdict, question."""
    e = html.escape
    runit = display_unit(rs.response_unit)
    n = rs.stats.get("n") if isinstance(getattr(rs, "stats", None), Mapping) else None
    title = (f"{e(type(rs).__name__)} <span style='{_MUTED}'>kind {e(repr(rs.kind))}</span> of "
             f"{e(header(rs.response, runit))}" + (f" fitted to {e(_fmt(n))} runs" if n is not None else ""))
    parts = []
    verdict = rs.adequacy
    fg, bg = _GOOD if verdict.startswith("adequate") else _BAD
    parts.append(f"<p style='{_P}'><strong>Adequacy:</strong> <span style='color:{fg};background:{bg};"
                 f"border-radius:4px;padding:1px 6px'>{e(verdict)}</span></p>")
    if verdict != rs.fit_adequacy:
        parts.append(f"<p style='{_P}'><strong>Fit diagnostics:</strong> {e(rs.fit_adequacy)}</p>")
    qn = rs.question
    if qn is None:
        parts.append(f"<p style='{_P}'><strong>Question:</strong> none stored</p>")
    else:
        side = qn.side or "upper"
        word = "largest" if side == "upper" else "smallest"
        what = (f"{word} {qn.solve} with {qn.response} \u2264 {_fmt(qn.target)} {display_unit(qn.unit)}"
                if qn.solve is not None and qn.target is not None else
                f"target {_fmt(qn.target)}, side {side}, solve {qn.solve}")
        parts.append(f"<p style='{_P}'><strong>Question:</strong> " + e(what.rstrip()) + "</p>")
    fac = pd.DataFrame({"factor": list(rs.factors), "low": [rs.coding[f][0] for f in rs.factors],
                        "high": [rs.coding[f][1] for f in rs.factors],
                        "unit": [display_unit(rs.units.get(f, "")) for f in rs.factors]})
    parts.append(_frame_table(fac, max_rows=len(fac) + 1))
    stats = []
    for key, label, unit in rs.html_statistics:
        if key in rs.stats:
            u = runit if unit == "response" else display_unit(unit)
            stats.append((header(label, u), rs.stats[key]))
    if stats:
        parts.append(_rows(stats))
    v = rs.validation
    if v:
        parts.append(f"<p style='{_P}'><strong>Validation:</strong> " + e(
            f"{v.get('n')} held-out runs, RMSE {_fmt(v.get('rmse'), 4)} {runit}, largest error "
            f"{_fmt(v.get('max_abs_error'), 4)} {runit}") + "</p>")
    if rs.study_hash:
        parts.append(f"<p style='{_P};{_MUTED}'>study hash {e(str(rs.study_hash))}</p>")
    return _box(title, "".join(parts), "hobm-surrogate")
