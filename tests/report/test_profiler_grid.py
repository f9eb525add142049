"""The profiler of a kind without a closed form (a GP): its precomputed grid, moved by script in Chromium.

The page interpolates (multilinearly) a grid of the surrogate's predictions and
intervals. Two outside facts fix what it must show:

* a multilinear interpolant reproduces its nodes, so with the sliders on grid
  nodes (the page's sliders step onto them) the readouts are rs.predict and
  rs.predict_interval to the 6 significant digits shown;
* between nodes the error of multilinear interpolation of a twice
  differentiable f is at most sum_i h_i**2 / 8 * max|d2f/dx_i2| over the cell
  (h_i the node spacing), so the readout is within that bound of rs.predict,
  and the limit (the first crossing of the interpolant) within that bound
  divided by the slope |df/dx_solve| of rs.limit's.

The same page also checks the quadratic's limit against rs.limit where the
first crossing is not the largest root (statuses high_feasible, low_infeasible).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy.interpolate import RegularGridInterpolator

import surrogate
from chromium import executable, move_sliders
from doe.report.profiler import profiler_data, profiler_html

pytestmark = pytest.mark.skipif(executable() is None, reason="chromium is not installed")

#: name, unit, low, high
FACTORS = [("a", "m", 0.0, 2.0), ("b", "s", -1.0, 1.0), ("c", "kg", 1.0, 3.0)]
TARGET = 3.5
#: shown digits of the page's numbers (toPrecision(6)): relative rounding at most 5e-6
SHOWN = 1e-5


def truth(a, b, c, side):
    """Smooth, rising in a (side upper) or falling in a (side lower); the GP's training function."""
    s = a if side == "upper" else 2.0 - a
    return np.exp(0.8 * s) + b ** 2 + 0.5 * s * b + 0.3 * c


def page(rs, target, solve, side) -> str:
    return ("<!doctype html><html><head><meta charset='utf-8'></head><body>"
            + profiler_html(rs, target, solve, side) + "</body></html>")


@pytest.fixture(params=["upper", "lower"])
def gp(request, monkeypatch):
    """A GP too large for the page to carry its Cholesky factor (the limit set to 0): the grid path."""
    from surrogate.gp import GaussianProcessSurrogate

    monkeypatch.setattr(GaussianProcessSurrogate, "EVALUABLE_ROWS", 0)
    side = request.param
    rng = np.random.default_rng(11)
    n = 30
    df = pd.DataFrame({f: rng.uniform(lo, hi, n) for f, _, lo, hi in FACTORS})
    df["y"] = truth(df["a"], df["b"], df["c"], side)
    rs = surrogate.fit(df, [f for f, *_ in FACTORS], "y", kind="gp",
                       coding={f: (lo, hi) for f, _, lo, hi in FACTORS},
                       units={**{f: u for f, u, *_ in FACTORS}, "y": "N"})
    return rs, side


def _curvature_bound(rs, x: dict, axes) -> float:
    """sum_i h_i^2/8 * max|d2f/dx_i2| over the grid cell holding x (central differences on 3 points a side)."""
    total = 0.0
    for i, f in enumerate(rs.factors):
        ax = np.asarray(axes[i])
        h = float(ax[1] - ax[0])
        j = int(np.clip(np.searchsorted(ax, x[f]) - 1, 0, len(ax) - 2))
        probes = np.linspace(ax[j], ax[j + 1], 3)
        d = h / 4
        worst = 0.0
        for v in probes:
            pts = {g: np.full(3, x[g]) for g in rs.factors}
            pts[f] = np.array([v - d, v, v + d])
            y = rs.predict(**pts)
            worst = max(worst, abs(y[0] - 2 * y[1] + y[2]) / d ** 2)
        total += h * h / 8 * worst
    # the maximum of |f''| is sampled, not known: twice the sampled value, the bound's safety margin
    return 2.0 * total


def _piecewise_limit(interp, rs, x: dict, solve: str, axes, side: str) -> tuple[float, str]:
    """First crossing of the interpolated prediction along ``solve`` from its feasible end (independent of the page)."""
    k = rs.factors.index(solve)
    lo, hi = rs.coding[solve]
    nodes = np.asarray(axes[k])
    vs = np.unique(np.concatenate([[lo, hi], nodes[(nodes > lo) & (nodes < hi)]]))
    if side == "lower":
        vs = vs[::-1]
    pts = np.array([[v if g == solve else x[g] for g in rs.factors] for v in vs])
    h = interp(pts) - TARGET
    if h[0] > 0:
        return np.nan, "low_infeasible" if side == "upper" else "high_infeasible"
    bad = np.nonzero(h > 0)[0]
    if not len(bad):
        return float(vs[-1]), "all_feasible"
    j = bad[0]
    v = vs[j - 1] + (vs[j] - vs[j - 1]) * (-h[j - 1]) / (h[j] - h[j - 1])
    return float(v), ("inside" if h[-1] > 0 else ("high_feasible" if side == "upper" else "low_feasible"))


def test_gp_grid_readouts_match_predict_on_nodes_and_the_interpolation_bound_between(gp, tmp_path):
    rs, side = gp
    data = profiler_data(rs, TARGET, "a", side)
    assert data["kind"] == "grid"
    axes = data["axes"]
    shape = tuple(len(a) for a in axes)
    interp = RegularGridInterpolator(axes, np.asarray(data["pred"], float).reshape(shape))
    html_ = page(rs, TARGET, "a", side)
    assert "Approximate: the gp surrogate has no closed form" in html_
    rng = np.random.default_rng(5)
    on_nodes = [{f: float(axes[i][rng.integers(1, shape[i] - 1)]) for i, f in enumerate(rs.factors)}
                for _ in range(4)]
    between = [{f: float(rng.uniform(lo, hi)) for f, _, lo, hi in FACTORS} for _ in range(4)]
    shown = move_sliders(html_, on_nodes + between, tmp_path)
    assert len(shown) == 8
    statuses = set()
    for n, got in enumerate(shown):
        x = got["x"]
        y = float(rs.predict(**x))
        if n < len(on_nodes):
            # the sliders step onto the nodes: the readouts are the surrogate's own numbers
            assert x == pytest.approx(on_nodes[n], abs=1e-12)
            lo, hi = rs.predict_interval(**x, kind="confidence", level=0.95)
            assert float(got["y"]) == pytest.approx(y, rel=SHOWN)
            assert float(got["lo"]) == pytest.approx(float(lo), rel=SHOWN)
            assert float(got["hi"]) == pytest.approx(float(hi), rel=SHOWN)
        else:
            ref = float(interp([[x[f] for f in rs.factors]])[0])
            assert float(got["y"]) == pytest.approx(ref, rel=SHOWN)  # the page's interpolation is multilinear
            bound = _curvature_bound(rs, x, axes)
            assert 0 < bound < 0.02 * abs(y)  # the grid is fine enough for the bound to mean something
            assert abs(float(got["y"]) - y) <= bound + SHOWN * abs(y)
        others = {f: v for f, v in x.items() if f != "a"}
        lim = rs.limit("a", target=TARGET, side=side, **others)
        ref_v, ref_st = _piecewise_limit(interp, rs, x, "a", axes, side)
        assert got["status"] == ref_st == lim.status
        statuses.add(lim.status)
        if np.isfinite(lim.value):
            assert float(got["limit"]) == pytest.approx(ref_v, rel=SHOWN, abs=1e-9)
            at = {**others, "a": lim.value}
            slope = abs(float(rs.predict(**{**at, "a": lim.value + 1e-4}) - rs.predict(**{**at, "a": lim.value - 1e-4}))) / 2e-4
            tol = _curvature_bound(rs, at, axes) / slope
            assert abs(float(got["limit"]) - lim.value) <= tol + SHOWN * abs(lim.value)
        else:
            assert got["limit"] == "\u2013"
    assert "inside" in statuses  # the settings exercise a crossing, not only the range's ends


def test_quadratic_limit_is_the_first_crossing_as_rs_limit(tmp_path):
    # y = 5 - 4u^2 + 3v - 4uv in coded u (a) and v (b), target 3: a band of infeasible u for
    # v = 0 (high_feasible: feasible again at the high end), none feasible at the low end for v = 0.8
    g = np.linspace(-1, 1, 5)
    u, v = (m.ravel() for m in np.meshgrid(g, g))
    df = pd.DataFrame({"a": 1 + u, "b": v, "y": 5 - 4 * u ** 2 + 3 * v - 4 * u * v})
    rs = surrogate.fit(df, ["a", "b"], "y", coding={"a": (0.0, 2.0), "b": (-1.0, 1.0)},
                       units={"a": "m", "b": "s", "y": "N"})
    settings = [{"a": 1.0, "b": b} for b in (0.0, 0.8, -0.5, -1.0)]
    for side in ("upper", "lower"):
        shown = move_sliders(page(rs, 3.0, "a", side), settings, tmp_path / side)
        statuses = set()
        for got in shown:
            lim = rs.limit("a", target=3.0, side=side, b=got["x"]["b"])
            assert got["status"] == lim.status
            statuses.add(lim.status)
            if np.isfinite(lim.value):
                assert float(got["limit"]) == pytest.approx(lim.value, rel=SHOWN)
            else:
                assert got["limit"] == "\u2013"
        assert statuses & {"high_feasible", "low_feasible"}  # the first crossing is not the largest root
