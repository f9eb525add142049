"""The closed-form first crossing of a quadratic at its edge cases, against the definition.

``limit_coded(a, b, c)`` is the largest v in [-1, 1] with ``a u^2 + b u + c <= 0`` on the
whole of [-1, v]. Each case below is worked out by hand from that definition, and the
generic scan-and-bisection (``first_crossing``, what every kind without a closed form
uses) must agree with it on the same polynomial.
"""

from __future__ import annotations

import numpy as np
import pytest

import warnings

from surrogate.inversion import LIMIT_STATUSES, first_crossing, limit_coded, quadratic_roots


def scan(a, b, c):
    u, code = first_crossing(lambda x, sl: a * x ** 2 + b * x + c, 1)
    return float(u[0]), LIMIT_STATUSES[int(code[0])]


@pytest.mark.parametrize("abc, limit, status", [
    # (u + 1)^2: zero at the low end, positive just above it: the limit is the low end
    ((1.0, 2.0, 1.0), -1.0, "inside"),
    # -u^2: touches 0 at u = 0 and is <= 0 everywhere: the whole range
    ((-1.0, 0.0, 0.0), 1.0, "all_feasible"),
    # -u^2 + u = -u (u - 1): crosses up at 0, back to exactly 0 (feasible) at the high end
    ((-1.0, 1.0, 0.0), 0.0, "high_feasible"),
    # u - 1 - 1e-13: its root is 1e-13 beyond the high end, so the whole range is feasible
    ((0.0, 1.0, -(1.0 + 1e-13)), 1.0, "all_feasible"),
    # u^2 - 1: zero at both ends, negative between: the whole range
    ((1.0, 0.0, -1.0), 1.0, "all_feasible"),
    # a constant 0: feasible everywhere
    ((0.0, 0.0, 0.0), 1.0, "all_feasible"),
    # (u - 0.5)^2 + 0.01 > 0 everywhere
    ((1.0, -1.0, 0.26), np.nan, "none_feasible"),
    # (u - 0.5)^2 - 0.01: infeasible at the low end, its vertex inside the range dips below 0
    ((1.0, -1.0, 0.24), np.nan, "low_infeasible"),
    # (u - 1.5)^2 - 0.1: negative only beyond the range (around 1.5), positive on all of it
    ((1.0, -3.0, 2.15), np.nan, "none_feasible"),
    # -u (u - 0.99): crosses up at 0, and is feasible again only past 0.99, beyond the last
    # scan cell's low end (0.984375): the high end's own value decides "high_feasible"
    ((-1.0, 0.99, 0.0), 0.0, "high_feasible"),
    # u + 0.99: its root -0.99 lies in the first scan cell [-1, -0.984375]
    ((0.0, 1.0, 0.99), -0.99, "inside"),
    # u - 0.99: its root lies in the last scan cell
    ((0.0, 1.0, -0.99), 0.99, "inside"),
    # 1e-3 - (u + 1): infeasible only on [-1, -0.999), inside the first scan cell
    ((0.0, -1.0, -1.0 + 1e-3), np.nan, "low_infeasible"),
    # u - (1 - 5e-13): f(1) = 5e-13 > 0, so the range is not all feasible, however close the root
    ((0.0, 1.0, -(1.0 - 5e-13)), 1.0 - 5e-13, "inside"),
])
def test_edge_cases_follow_the_definition(abc, limit, status):
    u, code = limit_coded(*abc)
    assert LIMIT_STATUSES[int(code)] == status
    assert float(u) == pytest.approx(limit, abs=1e-15, nan_ok=True)
    su, sstatus = scan(*abc)
    assert sstatus == status and su == pytest.approx(limit, abs=1e-6, nan_ok=True)


def test_the_closed_form_agrees_with_the_scan_on_random_quadratics():
    rng = np.random.default_rng(11)
    a, b, c = rng.normal(size=(3, 400))
    u, code = limit_coded(a, b, c)
    for i in range(400):
        su, sstatus = scan(a[i], b[i], c[i])
        assert LIMIT_STATUSES[int(code[i])] == sstatus, (a[i], b[i], c[i])
        assert float(u[i]) == pytest.approx(su, abs=1e-6, nan_ok=True)


@pytest.mark.parametrize("r1, r2", [(-1e-8, -0.5), (1e-8, 0.5), (0.5, 1.0), (-3.0, 2.0)])
def test_roots_keep_full_precision(r1, r2):
    # (u - r1)(u - r2): Vieta's coefficients; the small root of a pair far apart is where
    # the school formula loses digits to cancellation (5 of them for 1e-8 beside 0.5)
    got = quadratic_roots(1.0, -(r1 + r2), r1 * r2)
    assert float(got[0]) == pytest.approx(min(r1, r2), rel=1e-12)
    assert float(got[1]) == pytest.approx(max(r1, r2), rel=1e-12)


def test_degenerate_polynomials_answer_without_warnings():
    # a = 0 (a line), a = b = 0 (constants 0 and 1), no real roots (u^2 + 1), double roots
    # at 0 (u^2 feasible only there, -u^2 everywhere): the answers are chosen with
    # np.where, so the divisions by zero behind them must not reach the user as warnings
    a = np.array([0.0, 0.0, 0.0, 1.0, 1.0, -1.0])
    b = np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    c = np.array([-0.5, 0.0, 1.0, 1.0, 0.0, 0.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r1, r2 = quadratic_roots(a, b, c)
        u, code = limit_coded(a, b, c)
    assert r1[0] == 0.5 and np.isnan(r2[0]) and np.isnan(r1[1]) and np.isnan(r1[3])
    assert r1[4] == r2[4] == 0.0 and r1[5] == r2[5] == 0.0
    assert [LIMIT_STATUSES[int(k)] for k in code] == ["inside", "all_feasible", "none_feasible",
                                                      "none_feasible", "low_infeasible", "all_feasible"]
    assert u[0] == 0.5


def test_each_point_of_a_scan_gets_its_own_status():
    # two points scanned together: the first never feasible, the second feasible from -0.5 on
    # (infeasible at the low end): "none_feasible" and "low_infeasible", not one status for both
    def h(u, sl):
        shift = np.array([5.0, 0.0])[sl][:, None] if np.ndim(u) == 2 else np.array([5.0, 0.0])[sl]
        return -u - 0.5 + shift

    u, code = first_crossing(h, 2)
    assert [LIMIT_STATUSES[int(k)] for k in code] == ["none_feasible", "low_infeasible"]
    assert np.isnan(u).all()


def test_the_bracket_method_needs_fewer_evaluations_for_the_same_limit():
    calls = {"bisect": 0, "bracket": 0}

    def counted(method):
        def h(u, sl):
            calls[method] += 1
            return np.asarray(u) - 0.3
        return h

    ub, cb = first_crossing(counted("bisect"), 1, method="bisect")
    ur, cr = first_crossing(counted("bracket"), 1, method="bracket")
    assert ub[0] == pytest.approx(0.3, abs=1e-12) and ur[0] == pytest.approx(0.3, abs=1e-12)
    assert cb[0] == cr[0] == 0
    assert calls["bisect"] == 1 + 44  # the scan, then the documented 44 halvings
    assert calls["bracket"] < calls["bisect"] / 2


def test_more_points_than_one_chunk_holds():
    # 65536 // 129 = 508 points a chunk: 1200 points span three, each with its own limit
    n = 1200
    roots = np.linspace(-0.9, 0.9, n)

    def h(u, sl):
        r = roots[sl]
        return np.asarray(u) - (r[:, None] if np.ndim(u) == 2 else r)

    u, code = first_crossing(h, n)
    assert (code == 0).all() and u == pytest.approx(roots, abs=1e-12)
