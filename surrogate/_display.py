"""Notebook views: result tables (``to_frame``) and HTML (``_repr_html_``) of surrogates and results.

Every text that comes from the user or a file (factor and response names, units,
statuses, the study hash, verdicts) goes through :func:`html.escape` before it
enters HTML; DataFrames are rendered with pandas' ``to_html(escape=True)``.
"""

from __future__ import annotations

import html
import math
from collections.abc import Mapping

import numpy as np
import pandas as pd

#: Rows shown by a result's ``_repr_html_`` before it abbreviates the table.
HTML_MAX_ROWS = 20

_STYLE = "border-collapse:collapse;margin:0.2em 0"


def header(name: str, unit: str) -> str:
    """``"limit [m/s^2]"``; the bare name when the unit is empty."""
    return f"{name} [{unit}]" if unit else str(name)


def with_units(df: pd.DataFrame) -> pd.DataFrame:
    """A copy of ``df`` whose headers carry the units of ``df.attrs["units"]`` (column -> unit)."""
    units = dict(df.attrs.get("units") or {})
    out = df.copy()
    out.columns = [header(c, units.get(c, "")) for c in df.columns]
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
    e = html.escape
    body = "".join(f"<tr><th style='text-align:left;padding-right:1em'>{e(str(k))}</th>"
                   f"<td style='text-align:left'>{e(_fmt(v))}</td></tr>" for k, v in rows)
    return f"<table style='{_STYLE}'>{body}</table>"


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
        target = f" {_fmt(q.target)} {q.response_unit}".rstrip() if _scalar(res) else " target"
        title = f"{kind}: {q.solve} for {q.response} \u2264{target}{side}{conf}"
    title_html = e(title)
    if _scalar(res):
        frame = result_frame(res, units=True)
        rows = [(c, frame[c].iloc[0]) for c in frame.columns if c not in ("reason", "outcome")]
        if res.outcome != res.status:
            rows.append(("outcome", res.outcome))
        rows.append(("in plain words", res.reason))
        if res.what == "limit" and res.verification_note:
            rows.append(("check", res.verification_note))
        return f"<div><strong>{title_html}</strong>{_rows(rows)}</div>"
    frame = result_frame(res, units=True)
    counts = pd.Series(np.asarray(res.status, dtype=object).ravel()).value_counts()
    tally = ", ".join(f"{e(str(s))}: {int(c)}" for s, c in counts.items())
    table = frame.drop(columns=["reason"]).to_html(max_rows=HTML_MAX_ROWS, escape=True, index=False,
                                                   na_rep="NaN")
    return (f"<div><strong>{title_html}</strong><p>{frame.shape[0]} query points, shape "
            f"{e(str(np.shape(res.status)))}; status {tally}</p>{table}</div>")


def surrogate_html(rs) -> str:
    """``_repr_html_`` of a surrogate: kind, factors, response, statistics, verdict, question."""
    e = html.escape
    runit = rs.response_unit
    n = rs.stats.get("n") if isinstance(getattr(rs, "stats", None), Mapping) else None
    parts = [f"<div><strong>{e(type(rs).__name__)}</strong> (kind {e(repr(rs.kind))}) of "
             f"<strong>{e(header(rs.response, runit))}</strong>"
             + (f" fitted to {e(_fmt(n))} runs" if n is not None else "") + "</div>"]
    fac = "".join(
        f"<tr><td>{e(f)}</td><td>{e(_fmt(rs.coding[f][0]))}</td><td>{e(_fmt(rs.coding[f][1]))}</td>"
        f"<td>{e(rs.units.get(f, ''))}</td></tr>" for f in rs.factors)
    parts.append(f"<table style='{_STYLE}'><tr><th>factor</th><th>low</th><th>high</th><th>unit</th></tr>"
                 f"{fac}</table>")
    stats = []
    for key, label, unit in rs.html_statistics:
        if key in rs.stats:
            u = runit if unit == "response" else unit
            stats.append((header(label, u), rs.stats[key]))
    if stats:
        parts.append(_rows(stats))
    verdict = rs.adequacy
    colour = "#1a7f37" if verdict.startswith("adequate") else "#b42318"
    parts.append(f"<p><strong>Adequacy:</strong> <span style='color:{colour}'>{e(verdict)}</span></p>")
    if verdict != rs.fit_adequacy:
        parts.append(f"<p><strong>Fit diagnostics:</strong> {e(rs.fit_adequacy)}</p>")
    qn = rs.question
    if qn is None:
        parts.append("<p><strong>Question:</strong> none stored</p>")
    else:
        side = qn.side or "upper"
        word = "largest" if side == "upper" else "smallest"
        what = (f"{word} {qn.solve} with {qn.response} \u2264 {_fmt(qn.target)} {qn.unit or ''}"
                if qn.solve is not None and qn.target is not None else
                f"target {_fmt(qn.target)}, side {side}, solve {qn.solve}")
        parts.append("<p><strong>Question:</strong> " + e(what.rstrip()) + "</p>")
    v = rs.validation
    if v:
        parts.append("<p><strong>Validation:</strong> " + e(
            f"{v.get('n')} held-out runs, RMSE {_fmt(v.get('rmse'), 4)} {runit}, largest error "
            f"{_fmt(v.get('max_abs_error'), 4)} {runit}") + "</p>")
    if rs.study_hash:
        parts.append(f"<p><small>study hash {e(str(rs.study_hash))}</small></p>")
    return "<div class='hobm-surrogate'>" + "".join(parts) + "</div>"
