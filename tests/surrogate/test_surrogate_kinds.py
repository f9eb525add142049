"""Kinds behind one interface: the GP interpolates, reloads bit for bit; limits are first crossings;
the stored question drives the defaults; limit_grid answers a grid of the other factors."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import surrogate
from surrogate.errors import SurrogateError

A_RANGE = (0.5, 3.0)
B_RANGE = (0.0, 1.0)
# a bump: above 120 only on |a - 1.5| < sqrt(30 / 200), feasible again beyond it
BAND = (1.5 - np.sqrt(0.15), 1.5 + np.sqrt(0.15))


def bump(a, b):
    return 150.0 - 200.0 * (np.asarray(a) - 1.5) ** 2 + 0.0 * np.asarray(b)


def dip(a, b):
    return 100.0 + 200.0 * (np.asarray(a) - 1.5) ** 2 + 0.0 * np.asarray(b)


def _table(fun, n_a=13, n_b=3):
    a, b = np.meshgrid(np.linspace(*A_RANGE, n_a), np.linspace(*B_RANGE, n_b), indexing="ij")
    return pd.DataFrame({"a": a.ravel(), "b": b.ravel(), "y": fun(a, b).ravel()})


CODING = {"a": A_RANGE, "b": B_RANGE}


@pytest.fixture(scope="module", params=["quadratic", "gp"])
def bump_fit(request):
    fast = {"restarts": 1} if request.param == "gp" else {}
    return surrogate.fit(_table(bump), ["a", "b"], "y", kind=request.param, coding=CODING, **fast)


def test_gp_interpolates_a_known_function_at_its_training_points():
    x = np.linspace(0.0, 2.0, 9)
    f = lambda x: np.sin(3.0 * x) + 0.5 * x  # noqa: E731
    rs = surrogate.fit(pd.DataFrame({"x": x, "y": f(x)}), ["x"], "y", kind="gp")
    assert np.max(np.abs(rs.predict(x=x) - f(x))) < 1e-4
    assert np.all(rs.predict_std(x=x) < 1e-3)
    # between the training points it is uncertain, and still close to the function
    mid = 0.5 * (x[1:] + x[:-1])
    assert np.all(rs.predict_std(x=mid) > rs.predict_std(x=x[1:]))
    assert np.max(np.abs(rs.predict(x=mid) - f(mid))) < 0.05


def test_gp_reloads_to_bit_identical_predictions(tmp_path):
    d = _table(lambda a, b: 80 + 20 * np.sin(2 * a) + 15 * b * a, n_a=7, n_b=4)
    rs = surrogate.fit(d, ["a", "b"], "y", kind="gp", coding=CODING, target=90.0, solve="a")
    rs.save(tmp_path / "gp.json")
    back = surrogate.load(tmp_path / "gp.json")
    assert type(back) is surrogate.GaussianProcessSurrogate and back.kind == "gp"
    rng = np.random.default_rng(3)
    pts = {"a": rng.uniform(*A_RANGE, 500), "b": rng.uniform(*B_RANGE, 500)}
    assert np.array_equal(back.predict(**pts), rs.predict(**pts))
    assert np.array_equal(back.predict_std(**pts), rs.predict_std(**pts))
    lo1, hi1 = back.predict_interval(kind="prediction", **pts)
    lo2, hi2 = rs.predict_interval(kind="prediction", **pts)
    assert np.array_equal(lo1, lo2) and np.array_equal(hi1, hi2)
    b = np.linspace(*B_RANGE, 11)
    assert np.array_equal(back.limit(b=b).value, rs.limit(b=b).value, equal_nan=True)
    assert back.summary() == rs.summary() and back.to_json() == rs.to_json()
    # deterministic: a second fit is the same surrogate
    again = surrogate.fit(d, ["a", "b"], "y", kind="gp", coding=CODING, target=90.0, solve="a")
    assert np.array_equal(again.predict(**pts), rs.predict(**pts))


def test_first_crossing_never_jumps_an_infeasible_band(bump_fit):
    tol = 1e-9 if bump_fit.kind == "quadratic" else 2e-3
    r = bump_fit.limit("a", 120.0, b=0.5)
    # the prediction exceeds 120 between the roots, and meets it again at the high end
    assert r.status == "high_feasible" and r.value == pytest.approx(BAND[0], abs=tol)
    assert r.value < BAND[0] + tol  # never 3.0, the far end
    r = bump_fit.limit("a", 120.0, side="lower", b=0.5)
    assert r.status == "low_feasible" and r.value == pytest.approx(BAND[1], abs=tol)
    # vectorised over many points: the same answer
    v = bump_fit.limit("a", 120.0, b=np.linspace(0, 1, 7))
    assert np.all(np.abs(v.value - BAND[0]) <= tol) and set(v.status) == {"high_feasible"}
    # the window still shows both feasible pieces
    w = bump_fit.window("a", 120.0, b=0.5)
    assert w.n_intervals == 2
    assert w.intervals[0][1] == pytest.approx(BAND[0], abs=tol)
    assert w.intervals[1][0] == pytest.approx(BAND[1], abs=tol)


@pytest.mark.parametrize("kind", ["quadratic", "gp"])
def test_infeasible_start_gives_no_limit(kind):
    fast = {"restarts": 1} if kind == "gp" else {}  # one restart finds this simple optimum
    rs = surrogate.fit(_table(dip), ["a", "b"], "y", kind=kind, coding=CODING, **fast)
    r = rs.limit("a", 120.0, b=0.5)  # 300 N at a = 0.5, feasible only on the band
    assert r.status == "low_infeasible" and np.isnan(r.value)
    assert rs.limit("a", 90.0, b=0.5).status == "none_feasible"
    assert rs.limit("a", 1e4, b=0.5).status == "all_feasible"
    assert r.reason == surrogate.STATUS_TEXT["limit"]["low_infeasible"]


def test_conservative_limit_every_kind(bump_fit):
    nominal = bump_fit.limit("a", 120.0, b=0.5)
    cons = bump_fit.limit("a", 120.0, b=0.5, confidence=0.95)
    assert cons.value <= nominal.value + 1e-12
    if cons.status in ("inside", "high_feasible"):
        assert cons.bound == pytest.approx(120.0, abs=1e-6)
    _, hi = bump_fit.predict_interval(kind="prediction", level=0.9, a=cons.value, b=0.5)
    assert hi <= 120.0 + 1e-6  # the two-sided 90 % is the one-sided 95 % bound


def test_stored_question_sets_the_defaults(tmp_path):
    d = _table(lambda a, b: 60 + 30 * a + 10 * b, n_a=5, n_b=3)
    rs = surrogate.fit(d, ["a", "b"], "y", coding=CODING, units={"y": "N"},
                       question={"target": 100.0, "side": "upper", "solve": "a"})
    assert rs.question == surrogate.Question(100.0, "upper", "a", "y", "N")
    rs.save(tmp_path / "q.json")
    back = surrogate.load(tmp_path / "q.json")
    assert back.question == rs.question
    assert back.limit(b=0.2).value == pytest.approx((100 - 60 - 2) / 30)
    a, b = back.limit(b=0.2), rs.limit("a", 100.0, side="upper", b=0.2)
    assert (a.value, a.status) == (b.value, b.status)
    plain = surrogate.fit(d, ["a", "b"], "y", coding=CODING)
    assert plain.question is None and "question" not in plain.to_dict()
    with pytest.raises(SurrogateError, match="no target given"):
        plain.limit("a", b=0.2)
    with pytest.raises(SurrogateError, match="no factor to solve for"):
        plain.limit(target=100.0, b=0.2)
    with pytest.raises(SurrogateError, match="question side"):
        surrogate.fit(d, ["a", "b"], "y", side="up")
    with pytest.raises(SurrogateError, match="question solve"):
        surrogate.fit(d, ["a", "b"], "y", solve="c")


def test_limit_grid_matches_limit():
    d = _table(lambda a, b: 60 + 30 * a + 10 * b + 5 * a * b, n_a=5, n_b=5)
    rs = surrogate.fit(d, ["a", "b"], "y", coding=CODING, target=100.0, solve="a")
    g = rs.limit_grid(confidence=0.9)
    assert list(g.columns) == ["b", "limit", "predicted", "status", "limit_conservative", "bound",
                               "status_conservative"]
    assert np.allclose(g.b, np.linspace(*B_RANGE, surrogate.GRID_LEVELS))
    ref = rs.limit("a", 100.0, b=g.b.to_numpy())
    assert np.array_equal(g.limit.to_numpy(), ref.value)
    assert np.all(g.limit_conservative <= g.limit)
    assert g.attrs["units"]["limit"] == "" and g.attrs["target"] == 100.0
    assert len(rs.limit_grid(b=[0.1, 0.2, 0.3])) == 3


def test_unknown_kind_and_option_are_one_line_errors():
    d = _table(bump)
    with pytest.raises(SurrogateError, match="kind 'rbf' is unknown; allowed: quadratic, gp"):
        surrogate.fit(d, ["a", "b"], "y", kind="rbf")
    with pytest.raises(SurrogateError, match="option 'restarts' is not known to the quadratic kind"):
        surrogate.fit(d, ["a", "b"], "y", restarts=3)
    with pytest.raises(SurrogateError, match="predict_std is on the response scale"):
        surrogate.fit(_table(dip), ["a", "b"], "y", transform="log").predict_std(a=1.0, b=0.5)
