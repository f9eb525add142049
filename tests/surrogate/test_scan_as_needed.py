"""A costly limit scan reads each row only as far as its answer needs (surrogate.inversion._scan_as_needed).

The invariant: the limits and statuses of :func:`first_crossing` are those of the scan
over the whole grid, for any sign pattern (bands, a feasible high end, an infeasible
low end, no crossing at all), and the rows decided early are asked for fewer values.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from surrogate import inversion as inv


def _bands(params):
    """Rows of ``h(u) = sin(w u + p) + c``: bands of feasibility, crossings anywhere."""
    w, p, c = (np.asarray(x, dtype=float) for x in zip(*params))

    def h(u, sl):
        ex = (slice(None),) + (None,) * (np.ndim(u) - 1)
        return np.sin(w[sl][ex] * u + p[sl][ex]) + c[sl][ex]

    return h


rows = st.lists(st.tuples(st.floats(0.0, 40.0), st.floats(-3.2, 3.2), st.floats(-1.2, 1.2)), min_size=1, max_size=40)


@settings(max_examples=80, deadline=None)
@given(rows)
def test_limits_and_statuses_are_the_whole_grids(params):
    h = _bands(params)
    got = inv.first_crossing(h, len(params), method="bracket")
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(inv, "_SCAN_BLOCKS", 1)  # the whole grid at once
        want = inv.first_crossing(h, len(params), method="bracket")
    np.testing.assert_array_equal(got[1], want[1])
    np.testing.assert_array_equal(got[0], want[0])


def test_a_row_decided_early_is_asked_for_fewer_values():
    # h = a u^2 + b u + c per row: a crossing at -0.75; no crossing; infeasible at the low end
    # but feasible from -0.8 on; a band (-0.5, 0.5) with a feasible high end
    a, b, c = (np.array(x, dtype=float) for x in zip((0.0, 1.0, 0.75), (0.0, 0.0, -2.0), (0.0, -1.0, -0.8),
                                                      (-1.0, 0.0, 0.25)))
    asked = np.zeros(4, dtype=int)

    def h(u, sl):
        ex = (slice(None),) + (None,) * (np.ndim(u) - 1)
        asked[np.arange(4)[sl]] += np.shape(u)[1] if np.ndim(u) == 2 else 1
        return (a[sl][ex] * u + b[sl][ex]) * u + c[sl][ex]

    u, code = inv.first_crossing(h, 4, method="bracket")
    assert list(code) == [0, 1, 4, 2]
    np.testing.assert_allclose(u[[0, 3]], [-0.75, -0.5], atol=1e-11)
    assert u[1] == 1.0 and np.isnan(u[2])
    grid = inv.SCAN_GRID
    assert asked[1] == grid  # no crossing: the whole grid, and nothing to polish
    assert asked[2] < grid // 2  # decided at its first feasible value, no polish
    assert asked[0] < grid // 2 and asked[3] < grid // 2 + 40  # a block or two, the last value, the polish
