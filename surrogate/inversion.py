"""Inverting a quadratic surface in one factor: limits, feasible windows, optima.

With every other factor fixed, a (transformed) second-order model is a quadratic
in the one factor left free, ``eta(u) = a u^2 + b u + c`` in coded units
``u in [-1, 1]``. Its roots are closed-form, so a whole grid of fixed settings is
answered with a few array operations and no per-point root finding. The
functions here work on broadcast arrays of ``a, b, c`` and return coded values
and status codes, which index the status and reason tables defined here.

Kinds without a closed form use :func:`first_crossing`, :func:`scan_window` and
:func:`scan_minimum`: a dense vectorised scan of the coded range refined by
bisection (golden section for the minimum), over many query points at once.

Every status is explained in plain words in :data:`STATUS_TEXT` and in
``docs/surrogate.md``. A limit is the *first crossing*: for ``side="upper"`` the
largest ``v`` such that the prediction meets the target on the whole interval
from the low end of the range to ``v``, never a value beyond an infeasible band.
"""

from __future__ import annotations

import numpy as np

# Codes index the status/reason tables. Object arrays: a million results share a
# handful of str objects (8 bytes each) instead of copying fixed-width unicode.


def _table(items):
    out = np.empty(len(items), dtype=object)
    out[:] = items
    return out


LIMIT_STATUSES = _table(["inside", "all_feasible", "high_feasible", "none_feasible", "low_infeasible"])
LIMIT_REASONS = _table([
    "the prediction meets the target from the low end of the range up to this value and exceeds it just above",
    "the whole range meets the target",
    "the prediction meets the target up to this value, exceeds it on a band above, and meets it again "
    "at the high end; the limit stops at the first crossing (see window)",
    "the prediction exceeds the target over the whole range",
    "the prediction already exceeds the target at the low end of the range and meets it only further "
    "inside (see window): no limit from the low end",
])
# side="lower" (the smallest feasible value, for a factor the response falls
# with: a motion time) mirrors the range, u -> -u; its statuses mirror too.
LIMIT_STATUSES_LOWER = _table(["inside", "all_feasible", "low_feasible", "none_feasible", "high_infeasible"])
LIMIT_REASONS_LOWER = _table([
    "the prediction meets the target from the high end of the range down to this value and exceeds it just below",
    "the whole range meets the target",
    "the prediction meets the target down to this value, exceeds it on a band below, and meets it again "
    "at the low end; the limit stops at the first crossing (see window)",
    "the prediction exceeds the target over the whole range",
    "the prediction already exceeds the target at the high end of the range and meets it only further "
    "inside (see window): no limit from the high end",
])
WINDOW_STATUSES = _table(["inside", "all_feasible", "none_feasible"])
WINDOW_REASONS = _table([
    "the prediction meets the target on part of the range",
    "the whole range meets the target",
    "the prediction exceeds the target over the whole range",
])
OPTIMUM_STATUSES = _table(["inside", "boundary"])
OPTIMUM_REASONS = _table([
    "minimum of the prediction inside the range",
    "the prediction has no minimum inside the range; the better end is given",
])
EXTRAPOLATION = "extrapolation"
_EXTRA_REASON = "a fixed factor lies outside its design range; "

#: Every status of ``limit``, ``window`` and ``optimum`` in plain words (for reports).
STATUS_TEXT: dict[str, dict[str, str]] = {
    "limit": {
        **dict(zip(LIMIT_STATUSES, LIMIT_REASONS)),
        **{s: r for s, r in zip(LIMIT_STATUSES_LOWER, LIMIT_REASONS_LOWER) if s not in LIMIT_STATUSES},
        EXTRAPOLATION: "a fixed factor lies outside its design range: the value is computed anyway "
                       "but is not backed by runs (outcome holds the status it would have)",
    },
    "limit_lower": dict(zip(LIMIT_STATUSES_LOWER, LIMIT_REASONS_LOWER)),
    "window": {**dict(zip(WINDOW_STATUSES, WINDOW_REASONS)),
               EXTRAPOLATION: "a fixed factor lies outside its design range"},
    "optimum": {**dict(zip(OPTIMUM_STATUSES, OPTIMUM_REASONS)),
                EXTRAPOLATION: "a fixed factor lies outside its design range"},
}


def quadratic_roots(a, b, c):
    """Real roots ``r1 <= r2`` of ``a u^2 + b u + c``, NaN where absent.

    Uses the cancellation-free form ``q = -(b + sign(b) sqrt(D)) / 2``,
    ``roots = q / a, c / q``; a linear equation (``a == 0``) gives one root in
    ``r1`` and NaN in ``r2``.

    Returns
    -------
    r1, r2 : ndarray
        Broadcast shape of the inputs.
    """
    a, b, c = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (a, b, c)))
    disc = b * b - 4.0 * a * c
    with np.errstate(divide="ignore", invalid="ignore"):
        sq = np.sqrt(np.where(disc >= 0.0, disc, np.nan))
        sgn = np.where(b >= 0.0, 1.0, -1.0)
        q = -0.5 * (b + sgn * sq)
        x1 = np.where(a != 0.0, q / a, np.nan)
        x2 = np.where(q != 0.0, c / q, np.where(a != 0.0, 0.0, np.nan))
        lin = np.where(b != 0.0, -c / b, np.nan)
    quad = a != 0.0
    r1 = np.where(quad, np.fmin(x1, x2), lin)
    r2 = np.where(quad, np.fmax(x1, x2), np.nan)
    return r1, r2


# Roots a few ulps outside [-1, 1] are rounding, not extrapolation: accept, then clip.
_ROOT_TOL = 1e-12


def _in_range(r):
    with np.errstate(invalid="ignore"):
        return (r >= -1.0 - _ROOT_TOL) & (r <= 1.0 + _ROOT_TOL)


def limit_coded(a, b, c):
    """First crossing of ``a u^2 + b u + c <= 0`` from ``u = -1``.

    The largest ``v in [-1, 1]`` such that ``f(u) = a u^2 + b u + c <= 0`` for
    every ``u in [-1, v]``: the first root where ``f`` turns positive (its up
    crossing), never a root beyond an infeasible band.

    Returns
    -------
    u : ndarray
        Coded value (NaN when ``f(-1) > 0``).
    code : ndarray of int
        Index into :data:`LIMIT_STATUSES`.
    """
    a, b, c = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (a, b, c)))
    f_hi = a + b + c
    f_lo = a - b + c
    r1, r2 = quadratic_roots(a, b, c)
    distinct = ~np.isnan(r2) & (r1 < r2)
    # The root where f turns from <= 0 to > 0 as u grows. A convex f turns positive after
    # its larger root, a double root included: with f(-1) <= 0 that double root is -1
    # itself, where f touches 0 and rises. A concave double root only touches.
    up = np.where(a > 0.0, r2,
                  np.where(a < 0.0, np.where(distinct, r1, np.nan),
                           np.where(b > 0.0, r1, np.nan)))
    hi_ok = f_hi <= 0.0
    with np.errstate(invalid="ignore"):
        # a root a few ulps below 1 with f(1) <= 0 is rounding: the whole range is feasible
        up_in = _in_range(up) & (up < 1.0) & ~(hi_ok & (up > 1.0 - _ROOT_TOL))
    # the minimum of f over [-1, 1]: an end, or a convex vertex inside
    with np.errstate(divide="ignore", invalid="ignore"):
        v = np.where(a > 0.0, -b / (2.0 * a), np.nan)
        f_v = np.where(_in_range(v), c - b * b / (4.0 * a), np.inf)
    f_min = np.minimum(np.minimum(f_hi, f_lo), f_v)
    lo_ok = f_lo <= 0.0
    u = np.where(lo_ok, np.where(up_in, np.clip(up, -1.0, 1.0), 1.0), np.nan)
    code = np.where(
        lo_ok,
        np.where(up_in, np.where(hi_ok, 2, 0), 1),
        np.where(f_min <= 0.0, 4, 3),
    )
    return u, code


# Scan of the coded range for kinds without a closed form: 128 steps (a feature
# narrower than 1/64 of the range can be missed), then bisection of the
# bracketing cell: 2/128/2^44 < 1e-15 coded.
SCAN_GRID = 129
_BISECTIONS = 44
_CHUNK_ROWS = 1 << 16


def _chunks(n: int, grid: int):
    step = max(1, _CHUNK_ROWS // max(grid, 1))
    for start in range(0, n, step):
        yield slice(start, min(n, start + step))


def _polish(h, sl: slice, found: np.ndarray, lo_u: np.ndarray, hi_u: np.ndarray) -> np.ndarray:
    """The crossing inside each bracketing cell by SciPy's Chandrupatla root finder.

    Converges in a handful of evaluations where bisection takes 44; the value
    returned is the bracket's feasible end (``h <= 0``), so a limit is never on
    the infeasible side of the crossing, and a cell whose low end is a root
    (SciPy calls that bracket invalid) returns that end.
    """
    from scipy.optimize import elementwise

    rows = np.arange(sl.start, sl.stop)[found]
    a, b = lo_u[found], hi_u[found]

    def f(u, idx):
        return h(u, idx.astype(np.intp))

    res = elementwise.find_root(f, (a, b), args=(rows.astype(float),),
                                tolerances={"xatol": _POLISH_XATOL, "xrtol": 0.0})
    xl, xr = res.bracket
    fl, fr = res.f_bracket
    x = np.where(res.f_x <= 0.0, res.x, np.where(fl <= 0.0, xl, np.where(fr <= 0.0, xr, a)))
    # an invalid bracket (h(a) == 0) or no convergence: keep the cell's feasible low end
    x = np.where((res.status == 0) & np.isfinite(x), x, a)
    out = lo_u.copy()
    out[found] = np.clip(x, a, b)
    return out


#: absolute tolerance (coded units) of the crossing polished by :func:`_polish`
_POLISH_XATOL = 1e-12


def first_crossing(h, n: int, grid_n: int = SCAN_GRID, bisections: int = _BISECTIONS,
                   method: str = "bisect", scan=None):
    """First crossing of ``h(u) <= 0`` from ``u = -1`` for ``n`` query points, by scan and bisection.

    Parameters
    ----------
    h : callable
        ``h(u, sl)`` with ``u`` of shape ``(m,)`` or ``(m, n_grid)`` for the
        points ``sl`` (a slice of ``range(n)``); feasible where ``h <= 0``.
    n : int
        Number of query points.
    grid_n : int
        Scan points over [-1, 1].
    method : {"bisect", "bracket"}
        How the bracketing cell is refined: ``bisections`` halvings, or SciPy's
        Chandrupatla root finder (:func:`scipy.optimize.elementwise.find_root`)
        to 1e-12 coded, which needs far fewer evaluations of a costly ``h``
        (a GP's prediction).
    scan : callable, optional
        ``scan(u, sl)`` with the sign of ``h`` (``scan <= 0`` exactly where
        ``h <= 0``), for the scan over the grid, which reads signs only; it may
        skip work ``h`` needs for its values. Default: ``h``.

    Returns
    -------
    u : ndarray, shape (n,)
        The largest ``v`` with ``h <= 0`` on the whole scanned ``[-1, v]`` (NaN
        when ``h(-1) > 0``).
    code : ndarray of int, shape (n,)
        Index into :data:`LIMIT_STATUSES` (0 inside, 1 all feasible, 2 feasible
        again at the high end, 3 none feasible, 4 low end infeasible but some
        scanned value feasible).
    """
    grid = np.linspace(-1.0, 1.0, grid_n)
    u_out = np.full(n, np.nan)
    code = np.full(n, 3)
    for sl in _chunks(n, grid_n):
        m = sl.stop - sl.start
        if method == "bracket":  # a costly h: each row is scanned only as far as its answer needs
            ok = _scan_as_needed(h if scan is None else scan, grid, sl)
        else:
            ok = h(np.broadcast_to(grid, (m, grid_n)), sl) <= 0.0
        bad = ~ok
        first_bad = np.where(bad.any(axis=1), bad.argmax(axis=1), grid_n)
        lo_ok = ok[:, 0]
        found = lo_ok & (first_bad < grid_n)
        j = np.clip(first_bad, 1, grid_n - 1)
        lo_u = np.where(found, grid[j - 1], 0.0)
        hi_u = np.where(found, grid[j], 0.0)
        if method == "bracket" and found.any():
            lo_u = _polish(h, sl, found, lo_u, hi_u)
        elif found.any():  # no crossing in the chunk: nothing to refine (h would be asked in vain)
            for _ in range(bisections):
                mid = 0.5 * (lo_u + hi_u)
                feas = h(np.where(found, mid, 0.0), sl) <= 0.0
                lo_u = np.where(found & feas, mid, lo_u)
                hi_u = np.where(found & ~feas, mid, hi_u)
        u_out[sl] = np.where(lo_ok, np.where(found, lo_u, 1.0), np.nan)
        code[sl] = np.where(lo_ok, np.where(found, np.where(ok[:, -1], 2, 0), 1),
                            np.where(ok.any(axis=1), 4, 3))
    return u_out, code


#: column blocks of a costly scan (:func:`_scan_as_needed`): rows decided in a block skip the rest
_SCAN_BLOCKS = 4


def _scan_as_needed(scan, grid: np.ndarray, sl: slice) -> np.ndarray:
    """``scan(grid) <= 0`` for the rows of ``sl`` wherever :func:`first_crossing` reads it.

    The grid is scanned a block of columns at a time. A row feasible at the low end
    is decided at its first infeasible value (the crossing's cell; then only its
    last value is still needed, for the "feasible again at the high end" status);
    a row infeasible at the low end, at its first feasible value. Decided rows skip
    the later blocks, whose entries are left True: every status and cell comes out
    as from the whole grid.
    """
    m, g = sl.stop - sl.start, grid.size
    ok = np.ones((m, g), dtype=bool)
    rows = np.arange(m)
    seen_bad = np.zeros(m, dtype=bool)
    seen_ok = np.zeros(m, dtype=bool)
    has_last = np.zeros(m, dtype=bool)
    edges = np.unique(np.linspace(0, g, min(_SCAN_BLOCKS, g) + 1).round().astype(int))
    for c0, c1 in zip(edges[:-1], edges[1:]):
        if not rows.size:
            break
        where = sl if rows.size == m else (sl.start + rows).astype(np.intp)
        part = np.asarray(scan(np.broadcast_to(grid[c0:c1], (rows.size, c1 - c0)), where) <= 0.0)
        ok[rows, c0:c1] = part
        seen_bad[rows] |= ~part.all(axis=1)
        seen_ok[rows] |= part.any(axis=1)
        has_last[rows] = c1 == g
        rows = rows[~np.where(ok[rows, 0], seen_bad[rows], seen_ok[rows])]
    need = np.flatnonzero(ok[:, 0] & seen_bad & ~has_last)
    if need.size:
        ok[need, -1] = np.asarray(scan(np.broadcast_to(grid[-1:], (need.size, 1)),
                                       (sl.start + need).astype(np.intp)) <= 0.0)[:, 0]
    return ok


def scan_window(h, n: int, grid_n: int = SCAN_GRID, bisections: int = _BISECTIONS, max_intervals: int = 4):
    """Intervals of [-1, 1] where ``h(u) <= 0``, by scan and bisection of every boundary.

    Returns
    -------
    iv : ndarray, shape (n, max_intervals, 2)
        Coded intervals (interval, low/high), in increasing order, NaN-padded.
        More than ``max_intervals`` pieces: the last ones are dropped.
    code : ndarray of int, shape (n,)
        Index into :data:`WINDOW_STATUSES`.
    count : ndarray of int, shape (n,)
    """
    grid = np.linspace(-1.0, 1.0, grid_n)
    iv = np.full((n, max_intervals, 2), np.nan)
    count = np.zeros(n, dtype=int)
    code = np.full(n, 2)
    for sl in _chunks(n, grid_n):
        m = sl.stop - sl.start
        ok = h(np.broadcast_to(grid, (m, grid_n)), sl) <= 0.0
        change = ok[:, 1:] != ok[:, :-1]
        nb = change.sum(axis=1)
        width = int(nb.max()) if m else 0
        # the boundary cells of each row, first ones first, padded to the widest row
        idx = np.argsort(~change, axis=1, kind="stable")[:, :width]
        valid = np.arange(width)[None, :] < nb[:, None]
        a_, b_ = grid[idx], grid[idx + 1]
        start = np.take_along_axis(~ok[:, :-1], idx, axis=1)  # infeasible -> feasible
        for _ in range(bisections if width else 0):
            mid = 0.5 * (a_ + b_)
            feas = h(mid, sl) <= 0.0
            # keep the cell's feasible side on the boundary's side
            up = feas == start
            b_ = np.where(valid & up, mid, b_)
            a_ = np.where(valid & ~up, mid, a_)
        edge = np.where(start, b_, a_)
        for r in range(m):
            bounds = list(edge[r, :nb[r]])
            starts = list(start[r, :nb[r]])
            pieces = []
            cur = -1.0 if ok[r, 0] else None
            for e, st in zip(bounds, starts):
                if st:
                    cur = e
                elif cur is not None:
                    pieces.append((cur, e))
                    cur = None
            if cur is not None:
                pieces.append((cur, 1.0))
            pieces = pieces[:max_intervals]
            i = sl.start + r
            count[i] = len(pieces)
            for j, (lo, hi) in enumerate(pieces):
                iv[i, j] = (lo, hi)
            code[i] = 2 if not pieces else (1 if pieces == [(-1.0, 1.0)] else 0)
    return iv, code, count


_GOLDEN = 0.5 * (np.sqrt(5.0) - 1.0)


def scan_minimum(h, n: int, grid_n: int = SCAN_GRID, iterations: int = 80):
    """Minimum of ``h`` over [-1, 1] by scan and a golden-section refinement of the best cell.

    Returns
    -------
    u, f : ndarray, shape (n,)
        Minimiser (coded) and the minimum.
    code : ndarray of int, shape (n,)
        Index into :data:`OPTIMUM_STATUSES` (0 interior, 1 an end of the range).
    """
    grid = np.linspace(-1.0, 1.0, grid_n)
    u_out = np.empty(n)
    f_out = np.empty(n)
    code = np.empty(n, dtype=int)
    for sl in _chunks(n, grid_n):
        m = sl.stop - sl.start
        fg = h(np.broadcast_to(grid, (m, grid_n)), sl)
        j = fg.argmin(axis=1)
        a_ = grid[np.clip(j - 1, 0, grid_n - 1)]
        b_ = grid[np.clip(j + 1, 0, grid_n - 1)]
        x1 = b_ - _GOLDEN * (b_ - a_)
        x2 = a_ + _GOLDEN * (b_ - a_)
        f1, f2 = h(x1, sl), h(x2, sl)
        for _ in range(iterations):
            left = f1 <= f2  # the minimum is in [a, x2]
            a_ = np.where(left, a_, x1)
            b_ = np.where(left, x2, b_)
            x1, x2 = (np.where(left, b_ - _GOLDEN * (b_ - a_), x2),
                      np.where(left, x1, a_ + _GOLDEN * (b_ - a_)))
            fnew = h(np.where(left, x1, x2), sl)
            f1, f2 = np.where(left, fnew, f2), np.where(left, f1, fnew)
        u = 0.5 * (a_ + b_)
        fu = h(u, sl)
        ends = np.stack([fg[:, 0], fg[:, -1]], axis=1)
        best_end = ends.min(axis=1)
        end_u = np.where(fg[:, -1] < fg[:, 0], 1.0, -1.0)
        interior = (fu < best_end) & (j > 0) & (j < grid_n - 1)
        u_out[sl] = np.where(interior, u, end_u)
        f_out[sl] = np.where(interior, fu, best_end)
        code[sl] = np.where(interior, 0, 1)
    return u_out, f_out, code


def window_coded(a, b, c):
    """Intervals of ``[-1, 1]`` where ``a u^2 + b u + c <= 0``.

    Returns
    -------
    iv : ndarray, shape (..., 2, 2)
        Coded intervals (interval, low/high), NaN-padded; the first is the lower.
    code : ndarray of int
        Index into :data:`WINDOW_STATUSES`.
    """
    a, b, c = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (a, b, c)))
    shape = a.shape
    r1, r2 = quadratic_roots(a, b, c)
    nan = np.full(shape, np.nan)
    one = np.ones(shape)
    has2 = ~np.isnan(r2) & (r1 < r2)

    # Candidate pieces before clipping to [-1, 1]; at most two per point.
    # convex with two roots: [r1, r2]; concave with two roots: (-inf, r1], [r2, inf);
    # concave without distinct roots, or constant <= 0: everything;
    # linear: a half line.
    lo1 = np.full(shape, np.nan)
    hi1 = np.full(shape, np.nan)
    lo2 = np.full(shape, np.nan)
    hi2 = np.full(shape, np.nan)
    convex = a > 0.0
    concave = a < 0.0
    linear = a == 0.0

    m = convex & ~np.isnan(r1)  # includes a double root: the single point r1 == r2
    lo1 = np.where(m, r1, lo1)
    hi1 = np.where(m, np.where(np.isnan(r2), r1, r2), hi1)

    m = concave & has2
    lo1 = np.where(m, -np.inf, lo1)
    hi1 = np.where(m, r1, hi1)
    lo2 = np.where(m, r2, lo2)
    hi2 = np.where(m, np.inf, hi2)
    m = concave & ~has2
    lo1 = np.where(m, -np.inf, lo1)
    hi1 = np.where(m, np.inf, hi1)

    m = linear & (b > 0.0)
    lo1 = np.where(m, -np.inf, lo1)
    hi1 = np.where(m, r1, hi1)
    m = linear & (b < 0.0)
    lo1 = np.where(m, r1, lo1)
    hi1 = np.where(m, np.inf, hi1)
    m = linear & (b == 0.0) & (c <= 0.0)
    lo1 = np.where(m, -np.inf, lo1)
    hi1 = np.where(m, np.inf, hi1)

    def clip(lo, hi):
        lo_c = np.maximum(lo, -one)
        hi_c = np.minimum(hi, one)
        with np.errstate(invalid="ignore"):
            ok = lo_c <= hi_c
        return np.where(ok, lo_c, nan), np.where(ok, hi_c, nan)

    lo1, hi1 = clip(lo1, hi1)
    lo2, hi2 = clip(lo2, hi2)
    # Keep the lower interval first when only the second survived clipping.
    move = np.isnan(lo1) & ~np.isnan(lo2)
    lo1, hi1, lo2, hi2 = (
        np.where(move, lo2, lo1), np.where(move, hi2, hi1),
        np.where(move, nan, lo2), np.where(move, nan, hi2),
    )
    n = (~np.isnan(lo1)).astype(int) + (~np.isnan(lo2)).astype(int)
    whole = (n == 1) & (lo1 == -1.0) & (hi1 == 1.0)
    code = np.where(n == 0, 2, np.where(whole, 1, 0))
    iv = np.stack([np.stack([lo1, hi1], -1), np.stack([lo2, hi2], -1)], -2)
    return iv, code, n


def optimum_coded(a, b, c):
    """``u in [-1, 1]`` minimising ``a u^2 + b u + c``.

    Returns
    -------
    u : ndarray
    code : ndarray of int
        Index into :data:`OPTIMUM_STATUSES` (0 vertex inside, 1 boundary).
    """
    a, b, c = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (a, b, c)))
    with np.errstate(divide="ignore", invalid="ignore"):
        v = np.where(a > 0.0, -b / (2.0 * a), np.nan)
    v_in = _in_range(v)
    # Ties between the ends (b == 0 on a concave or flat curve) go to the low end.
    end = np.where(a + b + c < a - b + c, 1.0, -1.0)
    u = np.where(v_in, v, end)
    code = np.where(v_in, 0, 1)
    return u, code
