"""What a model's report section asks the simulator for beside the limit: its proxy's limit and a trace.

A model's :class:`~sim_backend.model.ReportSection` may name

* a ``proxy`` role: a response that stands in for the study's question, as a
  utilisation (it meets its stand-in threshold at 1, on the question's side).
  The simulator's own first crossing of the proxy is found at every point of
  the limit grid (``limits.csv``, or ``limit_check.csv`` without ``[refine]``)
  and set beside the question's limit there: ``proxy_limits.csv``;
* ``trace`` columns (column -> unit): the model's time history at the
  question's simulator limit at the nominal point (the centre of the other
  factors' ranges), those columns only: ``limit_trace.csv``.

Both answer with the simulator, never a surrogate: the proxy's limit is the
same root-finding (:func:`doe.limits.true_limits`) as the refinement's check,
and the trace is one run at the simulator's limit.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pandas as pd

from doe.folder.atomic import write_csv
from doe.folder.keys import code_version, content_key
from doe.limits import XTOL, point_key, true_limits

#: the ``proxy_limits.csv`` and ``limit_trace.csv`` this step writes
PROXY_FILE, TRACE_FILE = "proxy_limits.csv", "limit_trace.csv"


def declared(plan) -> tuple[str | None, dict[str, str]]:
    """The proxy response and the trace columns (column -> unit) the model's sections declare."""
    proxy, trace = None, {}
    for sec in plan.backend.declarations().get("report_sections", []):
        proxy = proxy or (sec.get("roles") or {}).get("proxy")
        trace.update(sec.get("trace") or {})
    return proxy, trace


def grid_file(ctx) -> Path | None:
    """The limit grid the comparison is made on: ``limits.csv`` (refined) or ``limit_check.csv``."""
    an = ctx.study.analysis
    name = "limits.csv" if ctx.study.refine is not None else "limit_check.csv" if an.limit_checks else None
    return ctx.out / name if name and (ctx.out / name).is_file() else None


def applies(ctx) -> bool:
    an = ctx.study.analysis
    # a fit that failed this time made no grid: a table left by an earlier run is not this study's
    if not an.fit or an.target is None or not an.solve or ctx.fit_error is not None:
        return False
    proxy, trace = declared(ctx.plan)
    return bool(proxy or trace)


def writes(ctx) -> list[str]:
    proxy, trace = declared(ctx.plan)
    return ([PROXY_FILE] if proxy else []) + ([TRACE_FILE] if trace else [])


def key(ctx) -> str | None:
    grid = grid_file(ctx)
    # the grid file carries the question's limits; the study hash the model and its settings
    return content_key("comparisons", ctx.study_hash, grid, code_version()) if grid is not None else None


def _grid(ctx, grid: Path) -> tuple[list[dict], list[dict]]:
    """The grid's points of the other factors, and the question's simulator limit and status at each."""
    study, an = ctx.study, ctx.study.analysis
    others = [f.name for f in study.factors if f.name != an.solve]
    table = pd.read_csv(grid)
    if "origin" in table.columns:
        table = table[table["origin"].astype(str) == "grid"]
    value, status = (("simulator_limit", "simulator_status") if "simulator_limit" in table.columns
                     else ("true_limit", "true_status"))
    points = [{o: float(r[o]) for o in others} for _, r in table.iterrows()]
    truths = [{"true_limit": float(r[value]), "true_status": str(r[status])} for _, r in table.iterrows()]
    return points, truths


def _tolerances(ctx) -> tuple[int, float]:
    """The scan and the root tolerance (fraction of the range) of the grid's own check."""
    from doe.refine import CHECK_SCAN, root_tolerance

    rf, solve = ctx.study.refine, ctx.study.factor(ctx.study.analysis.solve)
    if rf is None:
        return 9, XTOL
    return CHECK_SCAN, root_tolerance(rf, solve) / (solve.high - solve.low)


def run(ctx, key) -> list[Path]:
    grid = grid_file(ctx)
    if grid is None:
        return []
    plan, study, an = ctx.plan, ctx.study, ctx.study.analysis
    solve = study.factor(an.solve)
    proxy, trace = declared(plan)
    points, truths = _grid(ctx, grid)
    nominal = {f.name: 0.5 * (f.low + f.high) for f in study.factors if f.name != an.solve}
    known = {point_key(p): t for p, t in zip(points, truths)}
    scan, xtol = _tolerances(ctx)
    files = []
    if nominal and point_key(nominal) not in known:
        (row,) = true_limits(plan, ctx.sim, [nominal], scan=scan, xtol=xtol)
        known[point_key(nominal)] = row
    if proxy:
        files.append(_proxy_limits(ctx, points, truths, proxy, solve, scan, xtol))
    if trace:
        out = _limit_trace(ctx, nominal, known[point_key(nominal)], trace, solve)
        if out is not None:
            files.append(out)
    return files


def _proxy_limits(ctx, points, truths, proxy: str, solve, scan: int, xtol: float) -> Path:
    """``proxy_limits.csv``: the proxy's simulator limit beside the question's at each grid point."""
    an = ctx.study.analysis
    found = true_limits(ctx.plan, ctx.sim, points, scan=scan, xtol=xtol, response=proxy, target=1.0,
                        on_round=_progress(ctx, len(points)))
    rows = []
    for p, t, f in zip(points, truths, found):
        diff, bound = relative_difference(t["true_limit"], t["true_status"], f["true_limit"], f["true_status"],
                                          an.side)
        rows.append({**p, "simulator_limit": t["true_limit"], "simulator_status": t["true_status"],
                     "proxy_limit": f["true_limit"], "proxy_status": f["true_status"],
                     "proxy_rel_difference": diff, "difference_bound": bound})
    return write_csv(pd.DataFrame(rows), ctx.out / PROXY_FILE)


def _progress(ctx, n: int):
    import time

    t0 = time.perf_counter()
    sim = ctx.sim
    if sim.progress:
        from doe.summary import ProgressEvent

        sim.progress(ProgressEvent("limit", 0, n, 0.0, "proxy limits"))
    return lambda done: sim.tell("limit", done, n, t0, "proxy limits")


def relative_difference(limit: float, status: str, proxy: float, proxy_status: str, side: str
                        ) -> tuple[float, str]:
    """How far the proxy's limit is from the question's, relative to it, and what the number is.

    Signed so that positive means the proxy allows more than the question does
    (unsafe), negative that it allows less (conservative): ``(proxy - limit) /
    |limit|`` for ``side = "upper"``, mirrored for ``"lower"``. A limit at the end
    of the range with status ``all_feasible`` is only a bound on the real one
    (which lies beyond the range), so the difference is then ``"at most"`` (the
    question's limit is beyond the range: the proxy is more conservative than
    shown) or ``"at least"`` (the proxy's is: it is more unsafe than shown);
    ``"exact"`` when both are inside, ``"unknown"`` (NaN) when both are beyond
    the range or either has none.
    """
    sign = 1.0 if side == "upper" else -1.0
    a, b = status == "all_feasible", proxy_status == "all_feasible"
    if not (math.isfinite(limit) and math.isfinite(proxy)) or limit == 0 or (a and b):
        return math.nan, "unknown"
    diff = sign * (proxy - limit) / abs(limit)
    return float(diff), "at most" if a else "at least" if b else "exact"


def _limit_trace(ctx, nominal: dict, truth: dict, columns: dict[str, str], solve) -> Path | None:
    """``limit_trace.csv``: the declared trace columns of one run at the nominal point's simulator limit."""
    value, status = float(truth["true_limit"]), str(truth["true_status"])
    if status == "none_feasible":
        value = solve.low if ctx.study.analysis.side == "upper" else solve.high
    if not math.isfinite(value):
        return None  # a failed simulation before the limit: nothing to show
    study = ctx.study
    params = {f.parameter: float(nominal[f.name]) for f in study.factors if f.name != solve.name}
    params[solve.parameter] = value
    got: list[Any] = []
    ctx.sim.ensure([params], "limit", force=[True], quiet=True,
                   on_chunk=lambda idx, outcomes: got.extend(o.extra.get("trace") for o in outcomes))
    trace = got[0] if got else None
    if trace is None or any(c not in trace.columns for c in ("t", *columns)):
        return None
    out = pd.DataFrame({"t [s]": trace["t"].to_numpy(float)})
    for c, unit in columns.items():
        out[f"{c} [{unit}]"] = trace[c].to_numpy(float)
    for n, v in nominal.items():  # the point and the limit, on every row: the file stands alone
        out.insert(len(out.columns), f"{n} [{study.factor(n).units}]", float(v))
    out[f"{solve.name} [{solve.units}]"] = value
    out["limit_status"] = status
    if "events" in ctx.plan.backend.capabilities:  # the instants the report marks (e.g. the stop)
        for name, t in ctx.plan.backend.events(ctx.plan.prepared, params).items():
            out[f"{name} [s]"] = float(t)
    return write_csv(out, ctx.out / TRACE_FILE)
