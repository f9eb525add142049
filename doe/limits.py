"""The simulator's own limit of the solve factor, and the surrogate's limit checked against it.

The limit follows the *first-crossing rule* (the same rule as ``rs.limit``):
with ``[analysis] side = "upper"`` it is the largest value v of
``[analysis] solve`` such that the response meets ``[analysis] target`` on
the whole interval from the range's low end to v; ``side = "lower"`` mirrors
it (the smallest v feasible on the whole interval from v to the high end).
A value beyond an infeasible band is never a limit, and the response is never
assumed to be monotone.

How it is found on the simulator, at each point of the other factors:

1. *scan*: the response at ``scan`` evenly spaced values of the solve factor,
   walked from the feasible end (low for ``"upper"``) up to the first
   infeasible one. With a *hint* (the surrogate's limit) the two values
   ``hint -/+ hint_width`` are simulated first, with the scan values before
   them: when the response is feasible at every scan value up to
   ``hint - hint_width`` and infeasible at ``hint + hint_width``, the first
   crossing is bracketed without simulating the rest of the range;
2. *root*: ``scipy.optimize.brentq`` on the simulator inside that bracket
   (the last feasible and the first infeasible value).

Every evaluation is a run of the campaign's crash-safe store, and the points
are advanced together: each round of the scan or of the root-finding
simulates the values every point needs in ONE ``ensure`` call, so the
simulations of all points run in parallel. The root-finding of one point is
replayed from the store's values each round (brentq is deterministic), so
the results do not depend on the worker count or on what was simulated
before a crash.

Statuses (``true_status``):

``"inside"``
    the response meets the target at the feasible end and stops meeting it
    inside the range; the limit is that first crossing;
``"all_feasible"``
    the response meets the target at every scanned value of the range; the
    limit is the range's other end (high for ``"upper"``);
``"none_feasible"``
    the response misses the target already at the feasible end; no limit
    (NaN);
``"simulation failed: <reason>"``
    a simulation needed before the first crossing failed; no limit (NaN).

An infeasible band narrower than the scan spacing, between two feasible scan
values, can go unseen: ``scan`` sets that resolution.
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING, Any, Callable, Mapping, Sequence

import numpy as np

from doe.folder.store import run_key
from doe.summary import ProgressEvent

if TYPE_CHECKING:
    from doe.campaign.simulation import SimulationService

#: evenly spaced values of the solve factor scanned at each point (range ends included)
SCAN_POINTS = 9
#: half-width of the bracket tried first around a hint, as a fraction of the range
HINT_WIDTH = 0.02
#: brentq's absolute tolerance, as a fraction of the range
XTOL = 1e-6


class _Need(Exception):
    """Values of the solve factor not in the cache yet (the caller simulates them)."""

    def __init__(self, xs):
        super().__init__()
        self.xs = list(xs)


class _Failed(Exception):
    pass


class _Line:
    """The simulator along the solve factor at one point of the other factors."""

    def __init__(self, point_params: dict, solve_param: str, fingerprint: str, cache: dict,
                 response: str, target: float):
        self.base, self.solve = point_params, solve_param
        self.fp, self.cache = fingerprint, cache
        self.response, self.target = response, target
        self.used: dict[str, dict] = {}  # key -> params, every value this point looked at

    def params(self, x: float) -> dict:
        p = dict(self.base)
        p[self.solve] = float(x)
        return p

    def many(self, xs: Sequence[float]) -> list[float]:
        """``response - target`` at each x (feasible: <= 0); raises _Need for missing ones."""
        keyed = [(run_key(self.fp, self.params(x)), x) for x in xs]
        for k, x in keyed:
            self.used.setdefault(k, self.params(x))
        missing = [x for k, x in keyed if k not in self.cache]
        if missing:
            raise _Need(missing)
        out = []
        for k, _ in keyed:
            run = self.cache[k]
            out.append(math.nan if run.status != "done" else
                       float(run.responses[self.response]) - self.target)
        return out

    def reason(self, x: float) -> str:
        return self.cache[run_key(self.fp, self.params(x))].reason

    def __call__(self, x: float) -> float:
        (v,) = self.many([x])
        if math.isnan(v):
            raise _Failed(self.reason(x))
        return v


def _solve_line(f: _Line, low: float, high: float, upper: bool, hint: float | None,
                scan: int, hint_width: float, xtol: float) -> tuple[float, str]:
    """First crossing along one line (see the module docstring); raises _Need."""
    from scipy.optimize import brentq

    a, b = (low, high) if upper else (high, low)  # a: the feasible end

    def x_of(t: float) -> float:
        return a if t == 0.0 else b if t == 1.0 else a + t * (b - a)

    ts = [float(t) for t in np.linspace(0.0, 1.0, scan)]
    if hint is not None and math.isfinite(hint):
        th = min(max((hint - a) / (b - a), 0.0), 1.0)
        tl, tr = max(th - hint_width, 0.0), min(th + hint_width, 1.0)
        first = sorted({t for t in ts if t < tl} | {tl, tr})
    else:
        first = ts
    rest = [t for t in ts if t > first[-1]]

    last_ok = None
    for group in (first, rest):
        if not group:
            continue
        vals = f.many([x_of(t) for t in group])
        for t, v in zip(group, vals):
            if math.isnan(v):
                return math.nan, f"simulation failed: {f.reason(x_of(t))}"
            if v > 0.0:
                if last_ok is None:
                    return math.nan, "none_feasible"
                lo_x, hi_x = x_of(last_ok), x_of(t)
                try:
                    root = brentq(f, min(lo_x, hi_x), max(lo_x, hi_x), xtol=xtol, rtol=1e-12)
                except _Failed as exc:
                    return math.nan, f"simulation failed: {exc}"
                return float(root), "inside"
            last_ok = t
    return float(b), "all_feasible"


def true_limits(plan, sim: SimulationService, points: Sequence[Mapping[str, float]],
                hints: Sequence[float] | None = None, scan: int = SCAN_POINTS,
                hint_width: float | Sequence[float] = HINT_WIDTH,
                on_round: Callable[[int], None] | None = None,
                xtol: float = XTOL, response: str | None = None,
                target: float | None = None) -> list[dict[str, Any]]:
    """The simulator's first-crossing limit of ``[analysis] solve`` at each point.

    Parameters
    ----------
    plan : Plan
        The study's plan (:func:`doe.campaign.plan.prepare_design`).
    sim : SimulationService
        Its ``ensure(points, "limit", quiet=True)`` gives every run.
    points : sequence of dict
        Values of the other factors (factor name -> natural value).
    hints : sequence of float, optional
        A guess of each limit (the surrogate's), bracketed first.
    scan : int
        Values of the solve factor scanned over its range (>= 2).
    hint_width : float or sequence of float
        Half-width of the bracket around a hint, as a fraction of the range
        (one for all points, or one per point).
    on_round : callable, optional
        Called with the number of points finished after each simulated round.
    xtol : float
        brentq's absolute tolerance on the limit, as a fraction of the range.
    response, target : optional
        The response and its target (default ``[analysis] response`` and
        ``target``): another response's limit along the same lines.

    Returns
    -------
    list of dict
        Per point: ``true_limit`` (natural units, NaN when none), ``true_status``
        (see the module docstring), ``evaluations`` (distinct values of the
        solve factor simulated or read for this point) and ``keys`` (their
        store keys, in first-use order).
    """
    study, an = plan.study, plan.study.analysis
    solve = study.factor(an.solve)
    cache: dict[str, Any] = {}
    lines = []
    for p in points:
        base = {f.parameter: float(p[f.name]) for f in study.factors if f.name != an.solve}
        lines.append(_Line(base, solve.parameter, plan.fingerprint, cache, response or an.response,
                           an.target if target is None else float(target)))
    hints = [None] * len(lines) if hints is None else list(hints)
    xtol = xtol * (solve.high - solve.low)
    widths = ([float(hint_width)] * len(lines) if np.ndim(hint_width) == 0
              else [float(w) for w in hint_width])
    results: list[tuple[float, str] | None] = [None] * len(lines)
    pending = list(range(len(lines)))
    while pending:
        need: dict[str, dict] = {}
        still = []
        for i in pending:
            try:
                results[i] = _solve_line(lines[i], solve.low, solve.high, an.side == "upper",
                                         hints[i], scan, widths[i], xtol)
            except _Need as exc:
                still.append(i)
                for x in exc.xs:
                    prm = lines[i].params(x)
                    need.setdefault(run_key(plan.fingerprint, prm), prm)
        if need:
            cache.update(sim.ensure(list(need.values()), "limit", quiet=True))
        pending = still
        if on_round is not None:
            on_round(len(lines) - len(pending))
    return [{"true_limit": float(v), "true_status": s, "evaluations": len(ln.used),
             "keys": list(ln.used)} for (v, s), ln in zip(results, lines)]


def true_limit(plan, sim: SimulationService, point: Mapping[str, float], hint: float | None = None) -> dict[str, Any]:
    """:func:`true_limits` at one point (``true_limit``, ``true_status``, ``evaluations``)."""
    row = true_limits(plan, sim, [point], None if hint is None else [hint])[0]
    row.pop("keys")
    return row


def surrogate_limits(rs, an, points: Sequence[Mapping[str, float]], confidence: float | None = None
                     ) -> tuple[np.ndarray, np.ndarray]:
    """``rs.limit`` at every point at once: (values, statuses) as arrays."""
    if not points:
        return np.zeros(0), np.zeros(0, dtype=object)
    names = list(points[0])
    kw = {n: np.array([float(p[n]) for p in points]) for n in names}
    extra = {} if confidence is None else {"confidence": confidence}
    res = rs.limit(an.solve, target=an.target, side=an.side, at=kw, **extra)
    value = np.asarray(res.value, dtype=float).reshape(-1)
    status = np.asarray(res.status, dtype=object).reshape(-1)
    if value.size == 1 and len(points) > 1:
        value = np.full(len(points), value[0])
    if status.size == 1 and len(points) > 1:
        status = np.full(len(points), status[0], dtype=object)
    return value, status


def grid_verification(plan, checks: Sequence[Mapping[str, Any]], tolerance: float = 0.01) -> dict:
    """The ``verification`` record of a surrogate from its limit checks alone (no fresh points).

    ``checks`` are :func:`limit_checks` rows; the root tolerance is this module's
    :data:`XTOL` of the solve range, relative to the smallest simulator limit.
    """
    from surrogate.verification import summarise_grid

    an = plan.study.analysis
    solve = plan.study.factor(an.solve)
    truth = np.array([float(c["true_limit"]) for c in checks], dtype=float)
    nominal = np.array([float(c["surrogate_limit"]) for c in checks], dtype=float)
    finite = np.abs(truth[np.isfinite(truth) & (truth != 0)])
    resolution = XTOL * (solve.high - solve.low) / finite.min() if finite.size else 0.0
    return summarise_grid(side=an.side, tolerance=tolerance, nominal=nominal, truth=truth,
                          resolution=float(resolution),
                          against=f"the simulator's first crossing at the {len(checks)} points of "
                                  "[analysis] limit_checks")


def point_key(point: Mapping[str, float]) -> tuple:
    """A hashable form of a point of the other factors (for reusing truths)."""
    return tuple(sorted((k, float(v)) for k, v in point.items()))


def limit_checks(plan, sim: SimulationService, rs, truths_out: dict | None = None,
                 known: Mapping[tuple, dict] | None = None) -> list[dict[str, Any]]:
    """Surrogate limit against the simulator's at each ``[analysis] limit_checks`` point.

    The simulator's limits of all points are found together (see
    :func:`true_limits`), each warm-started at the surrogate's limit.
    ``truths_out``, when given, receives each point's :func:`true_limits` row
    (with its store keys) under :func:`point_key`; ``known`` (the same form)
    gives simulator limits already found, reused at the points it covers.

    Returns
    -------
    list of dict
        One per point: the other factors' values, ``true_limit``,
        ``surrogate_limit``, ``error`` (surrogate - true, natural units of the
        solve factor), ``true_status``, ``surrogate_status``, ``evaluations``.
    """
    an = plan.study.analysis
    checks = list(an.limit_checks)
    values, statuses = surrogate_limits(rs, an, checks)
    t0 = time.perf_counter()
    n = len(checks)
    if sim.progress:
        sim.progress(ProgressEvent("limit", 0, n, 0.0))

    def on_round(done):
        sim.tell("limit", done, n, t0)

    known = dict(known or {})
    todo = [i for i, p in enumerate(checks) if point_key(p) not in known]
    found = iter(true_limits(plan, sim, [checks[i] for i in todo],
                             hints=[values[i] for i in todo], on_round=on_round))
    truths = [known[point_key(p)] if point_key(p) in known else next(found) for p in checks]
    rows = []
    if truths_out is not None:
        truths_out.update((point_key(p), t) for p, t in zip(checks, truths))
    for point, truth, v, s in zip(checks, truths, values, statuses):
        row: dict[str, Any] = dict(point)
        row.update(true_limit=truth["true_limit"], surrogate_limit=float(v),
                   error=float(v) - truth["true_limit"], true_status=truth["true_status"],
                   surrogate_status=str(s), evaluations=truth["evaluations"])
        rows.append(row)
    return rows
