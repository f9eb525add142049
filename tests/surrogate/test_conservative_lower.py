"""A quadratic's conservative limit on either side against a dense scan of statsmodels' bound.

Outside truth: statsmodels' OLS prediction of a new run, ``obs_ci_upper`` of its two-sided
90 % interval (the one-sided 95 % upper prediction bound, t(0.95, df) sqrt(s² + x'Cx)), on
20,001 points of the solved factor. ``side="upper"`` is the largest value up to which the
bound stays at or below the target from the low end; ``side="lower"`` the smallest value from
which it stays there to the high end. The design is irregular and the other factor is off its
centre, so that x'Cx is not symmetric about the centre of the solved factor's range: a bound
solved in the mirrored variable with the variance left unmirrored is then visibly wrong.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from statsmodels.regression.linear_model import OLS

import surrogate

CODING = {"x": (0.0, 10.0), "z": (-2.0, 2.0)}


def _quadratic_columns(x, z):
    u = (np.asarray(x, float) - 5.0) / 5.0
    w = np.asarray(z, float) / 2.0
    u, w = np.broadcast_arrays(u, w)
    return np.column_stack([np.ones_like(u), u, w, u * w, u ** 2, w ** 2])


@pytest.fixture(scope="module")
def fitted():
    rng = np.random.default_rng(31)
    x = np.concatenate([rng.uniform(0.0, 10.0, 14), [0.0, 10.0, 10.0]])
    z = np.concatenate([rng.uniform(-2.0, 2.0, 14), [2.0, -2.0, 2.0]])
    # rises with x (upper side) ; the "falling" copy is its mirror image in x (lower side)
    y = 50.0 + 6.0 * x + 0.15 * x ** 2 + 4.0 * z - 1.2 * x * z + 4.0 * rng.standard_normal(len(x))
    return pd.DataFrame({"x": x, "z": z, "y": y})


def _scan(data, z, target, side):
    grid = np.linspace(*CODING["x"], 20001)
    res = OLS(data["y"].to_numpy(), _quadratic_columns(data["x"], data["z"])).fit()
    bound = res.get_prediction(_quadratic_columns(grid, z)).summary_frame(alpha=0.10)["obs_ci_upper"].to_numpy()
    ok = bound <= target
    if side == "upper":
        assert ok[0] and not ok[-1]  # the premise: a crossing inside the range
        j = int(np.argmin(ok))
        return grid[j - 1], grid[j]
    assert not ok[0] and ok[-1]
    j = len(ok) - int(np.argmin(ok[::-1]))
    return grid[j - 1], grid[j]


@pytest.mark.parametrize("z", [-1.7, 1.3])
@pytest.mark.parametrize("side", ["upper", "lower"])
def test_conservative_limit_is_the_dense_scan_of_the_prediction_bound(fitted, side, z):
    data = fitted if side == "upper" else fitted.assign(x=10.0 - fitted["x"])
    rs = surrogate.fit(data, ["x", "z"], "y", coding=CODING)
    target = float(rs.predict(x=5.5 if side == "upper" else 4.5, z=z))
    lo, hi = _scan(data, z, target, side)
    lim = rs.limit("x", target=target, side=side, confidence=0.95, z=z)
    assert lim.status == "inside"
    assert lo - 1e-9 <= lim.value <= hi + 1e-9
    assert lim.bound == pytest.approx(target, abs=1e-8 * abs(target))
    nominal = rs.limit("x", target=target, side=side, z=z).value
    assert (lim.value < nominal) if side == "upper" else (lim.value > nominal)


def test_lower_side_is_the_upper_side_of_the_mirrored_data(fitted):
    # mirroring x (x -> 10 - x) maps every lower-side answer onto an upper-side one
    up = surrogate.fit(fitted, ["x", "z"], "y", coding=CODING)
    down = surrogate.fit(fitted.assign(x=10.0 - fitted["x"]), ["x", "z"], "y", coding=CODING)
    for z in (-1.7, 0.4, 1.3):
        target = float(up.predict(x=5.5, z=z))
        a = up.limit("x", target=target, side="upper", confidence=0.9, z=z)
        b = down.limit("x", target=target, side="lower", confidence=0.9, z=z)
        assert b.value == pytest.approx(10.0 - a.value, abs=1e-7)
        assert b.bound == pytest.approx(a.bound, rel=1e-9)
