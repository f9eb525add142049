"""Inversion holds to its definitions: roots hit the target, statuses are right at the edges,
vectorised and scalar answers agree, windows and optima agree with dense scans."""

from __future__ import annotations

import numpy as np
import pytest

from surrogate_cases import HOBM_CODING
from surrogate.inversion import limit_coded, optimum_coded, quadratic_roots, window_coded

F = np.linspace(0.0, 20.0, 9)
M = np.linspace(10.0, 50.0, 7)
GRID_F, GRID_M = np.meshgrid(F, M, indexing="ij")


def test_limit_inside_hits_target_and_larger_values_exceed(hobm_fit):
    for target in (80.0, 120.0, 150.0):
        res = hobm_fit.limit("acceleration", target, friction=GRID_F, mass=GRID_M)
        inside = res.status == "inside"
        assert inside.any()
        p = hobm_fit.predict(friction=GRID_F, mass=GRID_M, acceleration=res.value)
        assert np.all(np.abs(p[inside] - target) <= 1e-9)
        assert np.allclose(res.predicted, p, rtol=0, atol=1e-10, equal_nan=True)
        lo, hi = HOBM_CODING["acceleration"]
        assert np.all((res.value[inside] >= lo) & (res.value[inside] <= hi))
        # every larger acceleration in the range exceeds the target
        for s in np.linspace(1e-6, 1.0, 25):
            larger = res.value + s * (hi - res.value)
            pl = hobm_fit.predict(friction=GRID_F, mass=GRID_M, acceleration=larger)
            ok = inside & (larger > res.value)
            assert np.all(pl[ok] > target)


def test_limit_statuses_at_the_edges(hobm_fit):
    lo, hi = HOBM_CODING["acceleration"]
    pmax = hobm_fit.predict(friction=10.0, mass=30.0, acceleration=np.linspace(lo, hi, 2001)).max()
    pmin = hobm_fit.predict(friction=10.0, mass=30.0, acceleration=np.linspace(lo, hi, 2001)).min()
    r = hobm_fit.limit("acceleration", pmax + 1.0, friction=10.0, mass=30.0)
    assert (r.status, r.value) == ("all_feasible", hi)
    r = hobm_fit.limit("acceleration", pmin - 1.0, friction=10.0, mass=30.0)
    assert r.status == "none_feasible" and np.isnan(r.value) and np.isnan(r.predicted)
    # target exactly the prediction at the high end: the high end itself is feasible
    p_hi = float(hobm_fit.predict(friction=10.0, mass=30.0, acceleration=hi))
    r = hobm_fit.limit("acceleration", p_hi, friction=10.0, mass=30.0)
    assert r.value == pytest.approx(hi, abs=1e-9)
    # a fixed factor outside its range: still answered, flagged
    r = hobm_fit.limit("acceleration", 120.0, friction=25.0, mass=30.0)
    assert r.status == "extrapolation" and "friction outside [0, 20]" in r.reason
    assert r.outcome in ("inside", "all_feasible", "none_feasible", "high_feasible")


def test_vectorised_equals_scalar(hobm_fit):
    vec = hobm_fit.limit("acceleration", 120.0, friction=GRID_F, mass=GRID_M)
    win = hobm_fit.window("friction", 120.0, mass=M, acceleration=2.0)
    assert win.intervals.shape == (len(M), 2, 2)
    for i in range(0, len(F), 2):
        for j in range(0, len(M), 2):
            s = hobm_fit.limit("acceleration", 120.0, friction=F[i], mass=M[j])
            assert isinstance(s.value, float) and isinstance(s.status, str)
            assert s.value == vec.value[i, j] or (np.isnan(s.value) and np.isnan(vec.value[i, j]))
            assert s.status == vec.status[i, j] and s.reason == vec.reason[i, j]
    for j in range(len(M)):
        s = hobm_fit.window("friction", 120.0, mass=M[j], acceleration=2.0)
        got = tuple((float(a), float(b)) for a, b in win.intervals[j] if not np.isnan(a))
        assert s.intervals == got and s.status == win.status.ravel()[j]


def test_broadcasting_scalars_and_arrays(hobm_fit):
    r = hobm_fit.limit("acceleration", 120.0, friction=F, mass=30.0)
    assert r.value.shape == F.shape
    p = hobm_fit.predict(friction=F[:, None], mass=M[None, :], acceleration=1.0)
    assert p.shape == (len(F), len(M))


@pytest.mark.parametrize("a,b,c", [(1.0, 0.2, -0.5), (-1.0, 0.3, 0.4), (0.0, 1.0, -0.2),
                                   (0.0, -1.0, -0.2), (2.0, 0.0, 0.5), (-2.0, 0.1, -3.0),
                                   (1e-14, 1.0, -0.3), (0.0, 0.0, -1.0), (0.0, 0.0, 1.0),
                                   (1.0, 0.0, 0.0), (-1.0, 0.0, 0.5)])
def test_coded_solvers_against_a_dense_scan(a, b, c):
    u = np.linspace(-1, 1, 200001)
    f = a * u ** 2 + b * u + c
    feas = f <= 0
    val, code = limit_coded(a, b, c)
    if not feas.any():
        assert int(code) == 3 and np.isnan(val)
    elif not feas[0]:
        # the low end already exceeds the target: no limit from it (first-crossing rule)
        assert int(code) == 4 and np.isnan(val)
    else:
        # the end of the first feasible stretch from the low end, never beyond a band
        stretch = u[: np.argmin(feas)] if not feas.all() else u
        assert float(val) == pytest.approx(stretch.max(), abs=2e-5)
        if feas.all():
            assert int(code) == 1
        elif feas[-1]:
            assert int(code) == 2
    iv, wcode, n = window_coded(a, b, c)
    inside = np.zeros_like(feas)
    for lo, hi in iv:
        if not np.isnan(lo):
            inside |= (u >= lo - 1e-12) & (u <= hi + 1e-12)
    # the scan and the intervals agree except within a scan step of a root
    assert np.mean(inside == feas) > 1 - 3e-5
    opt, ocode = optimum_coded(a, b, c)
    assert a * opt ** 2 + b * opt + c <= f.min() + 1e-12


def test_roots_are_accurate_without_cancellation():
    # b^2 >> 4ac: the naive formula loses the small root completely
    r1, r2 = quadratic_roots(1.0, 1e8, 1.0)
    assert r2 == pytest.approx(-1e-8, rel=1e-12)


def test_window_matches_dense_scan(hobm_fit):
    x = np.linspace(*HOBM_CODING["friction"], 40001)
    for target in (90.0, 120.0, 160.0):
        w = hobm_fit.window("friction", target, mass=30.0, acceleration=2.0)
        p = hobm_fit.predict(friction=x, mass=30.0, acceleration=2.0)
        feas = p <= target
        covered = np.zeros_like(feas)
        for lo, hi in w.intervals:
            covered |= (x >= lo) & (x <= hi)
        assert np.mean(covered == feas) > 0.9995
        if w.status == "inside":
            for lo, hi in w.intervals:
                for end in (lo, hi):
                    if HOBM_CODING["friction"][0] < end < HOBM_CODING["friction"][1]:
                        pe = hobm_fit.predict(friction=end, mass=30.0, acceleration=2.0)
                        assert abs(float(pe) - target) <= 1e-9


def test_optimum_matches_dense_scan(hobm_fit):
    x = np.linspace(*HOBM_CODING["friction"], 40001)
    for m in (10.0, 30.0, 50.0):
        o = hobm_fit.optimum("friction", mass=m, acceleration=1.5)
        p = hobm_fit.predict(friction=x, mass=m, acceleration=1.5)
        assert o.predicted <= p.min() + 1e-9
        assert o.value == pytest.approx(x[p.argmin()], abs=1e-3)
        lo, hi = HOBM_CODING["friction"]
        assert o.status == ("inside" if lo < o.value < hi else "boundary")


def test_conservative_limit_uses_the_prediction_bound(hobm_fit):
    plain = hobm_fit.limit("acceleration", 120.0, friction=GRID_F, mass=GRID_M)
    safe = hobm_fit.limit("acceleration", 120.0, confidence=0.95, friction=GRID_F, mass=GRID_M)
    both = (plain.status == "inside") & (safe.status == "inside")
    assert both.any()
    assert np.all(safe.value[both] < plain.value[both])
    assert np.all(np.abs(safe.bound[both] - 120.0) <= 1e-6)
    # the bound is the upper end of a two-sided prediction interval at level 2*0.95-1
    i = np.argwhere(both)[0]
    _, hi = hobm_fit.predict_interval(kind="prediction", level=0.90, friction=GRID_F[tuple(i)],
                                      mass=GRID_M[tuple(i)], acceleration=safe.value[tuple(i)])
    assert float(hi) == pytest.approx(120.0, abs=1e-6)
    s = hobm_fit.limit("acceleration", 120.0, confidence=0.95, friction=float(GRID_F[tuple(i)]),
                       mass=float(GRID_M[tuple(i)]))
    assert s.value == safe.value[tuple(i)] and s.status == "inside"


def test_bad_inversion_requests_raise(hobm_fit):
    from doe.errors import SurrogateError

    with pytest.raises(SurrogateError, match="unknown factor 'speed'"):
        hobm_fit.limit("speed", 120.0, friction=1.0, mass=20.0)
    with pytest.raises(SurrogateError, match="missing value for factor 'mass'"):
        hobm_fit.limit("acceleration", 120.0, friction=1.0)
    with pytest.raises(SurrogateError, match="cannot also be fixed"):
        hobm_fit.limit("acceleration", 120.0, friction=1.0, mass=20.0, acceleration=1.0)
    with pytest.raises(SurrogateError, match="must be numeric"):
        hobm_fit.limit("acceleration", 120.0, friction="ten", mass=20.0)
    with pytest.raises(SurrogateError, match="confidence must be in"):
        hobm_fit.limit("acceleration", 120.0, confidence=95, friction=1.0, mass=20.0)


@pytest.fixture(scope="module")
def falling_fit():
    """A surface that falls with friction (300 N minus the HOBM-like effort)."""
    import surrogate
    from surrogate_cases import face_centred_ccd, hobm_effort

    d = face_centred_ccd(HOBM_CODING, centre=3)
    d["y"] = 300.0 - hobm_effort(d.friction, d.mass, d.acceleration)
    return surrogate.fit(d, list(HOBM_CODING), "y", coding=HOBM_CODING)


def test_lower_limit_hits_target_and_smaller_values_exceed(falling_fit):
    """side="lower": the smallest v with the prediction on target over all of [v, high]."""
    rs = falling_fit
    lo, hi = HOBM_CODING["friction"]
    accs = np.linspace(*HOBM_CODING["acceleration"], 5)
    checked = 0
    for target in (180.0, 200.0, 220.0):
        res = rs.limit("friction", target, side="lower", mass=GRID_M, acceleration=accs[2])
        win = rs.window("friction", target, mass=GRID_M, acceleration=accs[2])
        inside = res.status == "inside"
        checked += int(inside.sum())
        p = rs.predict(friction=res.value, mass=GRID_M, acceleration=accs[2])
        assert np.all(np.abs(p[inside] - target) <= 1e-9)
        for s in np.linspace(1e-6, 1.0, 25):
            smaller = res.value - s * (res.value - lo)
            ps = rs.predict(friction=smaller, mass=GRID_M, acceleration=accs[2])
            ok = inside & (smaller < res.value)
            assert np.all(ps[ok] > target)
            larger = res.value + s * (hi - res.value)
            assert np.all(rs.predict(friction=larger, mass=GRID_M, acceleration=accs[2])[inside] <= target + 1e-9)
        # the limit starts the feasible interval that reaches the high end, if one does
        n = win.n_intervals
        last = np.take_along_axis(win.intervals, np.maximum(n - 1, 0)[..., None, None], axis=-2)[..., 0, :]
        reaches = (n > 0) & (last[..., 1] == hi)
        np.testing.assert_allclose(res.value[reaches], last[..., 0][reaches], rtol=0, atol=1e-9)
        assert np.all(np.isnan(res.value[~reaches]))
    assert checked > 5
    # conservative bound at 50 % is the prediction itself: same answer
    a = rs.limit("friction", 200.0, side="lower", mass=30.0, acceleration=accs[2])
    b = rs.limit("friction", 200.0, side="lower", confidence=0.5, mass=30.0, acceleration=accs[2])
    assert b.value == pytest.approx(a.value, abs=1e-6) and b.status == a.status
    with pytest.raises(Exception, match="side"):
        rs.limit("friction", 120.0, side="left", mass=30.0, acceleration=accs[2])
