"""The closed-form first crossing of a quadratic at its edge cases, against the definition.

``limit_coded(a, b, c)`` is the largest v in [-1, 1] with ``a u^2 + b u + c <= 0`` on the
whole of [-1, v]. Each case below is worked out by hand from that definition, and the
generic scan-and-bisection (``first_crossing``, what every kind without a closed form
uses) must agree with it on the same polynomial.
"""

from __future__ import annotations

import numpy as np
import pytest

from surrogate.inversion import LIMIT_STATUSES, first_crossing, limit_coded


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
