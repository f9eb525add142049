"""Several responses: overlaid constraints and Derringer–Suich desirability against hand-computed values."""

from __future__ import annotations

import itertools

import numpy as np
import pandas as pd
import pytest

import surrogate
from surrogate.errors import SurrogateError
from surrogate.multi import Constraint, Desirability

CODING = {"a": (0.0, 1.0), "b": (0.0, 1.0)}


def _linear(name, ca, cb, c0=0.0):
    pts = np.array(list(itertools.product([0.0, 0.5, 1.0], repeat=2)))
    d = pd.DataFrame(pts, columns=["a", "b"])
    d[name] = c0 + ca * d.a + cb * d.b
    return surrogate.fit(d, ["a", "b"], name, coding=CODING, model="first-order")


def test_derringer_suich_on_two_linear_surfaces_has_the_closed_form_optimum():
    # y1 = 10 a (maximise on [0, 10]): d1 = a; y2 = 10 a (minimise on [0, 10]): d2 = 1 - a;
    # y3 = 10 b (target 3 in [0, 10]): d3 = 1 at b = 0.3. With importances 2, 1, 1
    # D = (a^2 (1 - a) d3)^(1/4), largest at a = 2/3, b = 0.3: D = (4/27)^(1/4).
    surf = {"y1": _linear("y1", 10, 0), "y2": _linear("y2", 10, 0), "y3": _linear("y3", 0, 10)}
    specs = [Desirability("y1", "maximize", 0, 10, importance=2.0),
             Desirability("y2", "minimize", 0, 10),
             Desirability("y3", "target", 0, 10, target=3.0)]
    res = surrogate.desirability(surf, specs)
    assert res.point["a"] == pytest.approx(2 / 3, abs=1e-6)
    assert res.point["b"] == pytest.approx(0.3, abs=1e-6)
    assert res.overall == pytest.approx((4 / 27) ** 0.25, abs=1e-10)
    assert res.individual["y3"] == pytest.approx(1.0, abs=1e-6)
    assert surrogate.desirability(surf, specs).point == res.point  # deterministic
    # the weight bends d: d1 = a^2 and d2 = 1 - a with equal importance -> a = 2/3 too
    res2 = surrogate.desirability(surf, [Desirability("y1", "maximize", 0, 10, weight=2.0),
                                         Desirability("y2", "minimize", 0, 10)])
    assert res2.point["a"] == pytest.approx(2 / 3, abs=1e-6)
    assert res2.overall == pytest.approx((4 / 27) ** 0.5, abs=1e-10)
    # held factor: b fixed at 0.9 -> d3 = (10 - 9) / 7
    res3 = surrogate.desirability(surf, specs, b=0.9)
    assert res3.point["b"] == 0.9 and res3.individual["y3"] == pytest.approx(1 / 7, abs=1e-9)


def test_desirability_functions_follow_derringer_suich():
    d = Desirability("y", "target", 2.0, 12.0, target=4.0, weight=0.5)
    np.testing.assert_allclose(d([1.0, 3.0, 4.0, 8.0, 13.0]), [0.0, 0.5 ** 0.5, 1.0, 0.5 ** 0.5, 0.0])
    np.testing.assert_allclose(Desirability("y", "minimize", 0, 4)([-1, 1, 5]), [1.0, 0.75, 0.0])
    with pytest.raises(SurrogateError, match="low < target < high"):
        Desirability("y", "target", 0, 4, target=5)
    with pytest.raises(SurrogateError, match="finite low < high"):
        Desirability("y", "maximize", 4, 0)


def test_overlay_limit_is_the_smallest_first_crossing():
    # y1 = 10 a + 5 b <= 8  -> a <= (8 - 5 b) / 10;  y2 = 20 - 10 a >= 12.5 -> a <= 0.75
    surf = [_linear("y1", 10, 5), _linear("y2", -10, 0, 20)]
    cons = [Constraint("y1", "<=", 8.0), Constraint("y2", ">=", 12.5)]
    for b, want, binding in [(0.2, 0.7, 0), (0.0, 0.75, 1)]:
        t = surrogate.constrained_limit(surf, cons, "a", b=b)
        assert t.limit.iloc[0] == pytest.approx((8 - 5 * b) / 10, abs=1e-10)
        assert t.limit.iloc[1] == pytest.approx(0.75, abs=1e-10)
        assert t.limit.iloc[-1] == pytest.approx(want, abs=1e-10) and t.status.iloc[-1] == "inside"
        assert list(t.binding[:2]) == [binding == 0, binding == 1]
        # the <= constraint's own limit is the surrogate's first-crossing limit
        assert t.limit.iloc[0] == pytest.approx(surf[0].limit("a", target=8.0, b=b).value, abs=1e-8)
    # lower side: the largest of the first crossings from the high end; y2 >= 12.5 fails at a = 1
    t = surrogate.constrained_limit(surf, [Constraint("y1", ">=", 3.0)], "a", side="lower", b=0.2)
    assert t.limit.iloc[-1] == pytest.approx(0.2, abs=1e-10)
    assert surrogate.constrained_limit(surf, cons, "a", side="lower", b=0.2).status.iloc[-1] == "none_feasible"
    ov = surrogate.overlay(surf, cons, x="a", y="b", n=41)
    A, B = np.meshgrid(ov.xs, ov.ys)
    want = (10 * A + 5 * B <= 8) & (20 - 10 * A >= 12.5)
    off = (np.abs(10 * A + 5 * B - 8) > 1e-9) & (np.abs(20 - 10 * A - 12.5) > 1e-9)  # on a boundary: round-off
    np.testing.assert_array_equal(ov.feasible[off], want[off])
    assert ov.feasible.shape == (41, 41) and 0 < ov.fraction < 1
    with pytest.raises(SurrogateError, match="no surrogate of response 'y9'"):
        surrogate.overlay(surf, [Constraint("y9", "<=", 1)], x="a", y="b")
    with pytest.raises(SurrogateError, match="allowed '<=' or '>='"):
        Constraint("y1", "<", 1.0)
