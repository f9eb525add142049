"""The trapezoidal move on its own, against closed-form kinematics at every switch and between.

Position, speed and acceleration of a rest-to-rest trapezoid (or triangle) are
written out here from the textbook formulas; :meth:`TrapezoidalMove.sample`
and the batched runner's :meth:`TrapezoidalMove.sample_into` must both give
them, right-continuous at the switch times 0, t_a, t_m - t_a and t_m.
"""

from __future__ import annotations

import numpy as np
import pytest

from doe.errors import ParameterError
from sim_backend.trajectory import TrapezoidalMove

CASES = {
    # start, end, acceleration, cruise speed: trapezoid, triangle, a vertical move, a slow long one
    "trapezoid": ((1.3, 1.2, 1.0), (2.3, -0.6, 1.0), 1.5, 1.0),
    "triangle": ((1.3, 1.2, 1.0), (2.3, -0.6, 1.0), 0.8, 5.0),
    "vertical": ((1.6, 0.2, 0.5), (1.6, 0.2, 1.4), 2.0, 0.6),
    "just-reaches-cruise": ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), 1.0, 1.0),
}


def closed_form(t, start, end, a, vmax):
    start, end = np.asarray(start, float), np.asarray(end, float)
    length = np.linalg.norm(end - start)
    d = (end - start) / length
    v = min(vmax, np.sqrt(a * length))
    ta = v / a
    tm = length / v + ta
    tc = tm - ta
    s, sd, sdd = [], [], []
    for x in np.atleast_1d(t):
        if x < 0:
            s.append(0.0), sd.append(0.0), sdd.append(0.0)
        elif x < ta:
            s.append(0.5 * a * x * x), sd.append(a * x), sdd.append(a)
        elif x < tc:
            s.append(0.5 * a * ta * ta + v * (x - ta)), sd.append(v), sdd.append(0.0)
        elif x < tm:
            s.append(length - 0.5 * a * (tm - x) ** 2), sd.append(a * (tm - x)), sdd.append(-a)
        else:
            s.append(length), sd.append(0.0), sdd.append(0.0)
    s, sd, sdd = map(np.array, (s, sd, sdd))
    return start + s[:, None] * d, sd[:, None] * d, sdd[:, None] * d, (ta, tc, tm, v, length)


def times(ta, tc, tm):
    """Every switch, a hair either side of it, and a fine grid through the whole move (sorted)."""
    eps = 1e-7
    switches = [0.0, ta, tc, tm]
    pts = [x + e for x in switches for e in (-eps, 0.0, eps)]
    return np.unique(np.concatenate([pts, np.linspace(-0.3, tm + 0.7, 1201)]))


@pytest.mark.parametrize("case", CASES, ids=list(CASES))
def test_sample_and_sample_into_are_the_closed_form_trapezoid(case):
    start, end, a, vmax = CASES[case]
    move = TrapezoidalMove(start, end, a, vmax, dwell=0.5)
    _, _, _, (ta, tc, tm, v, length) = closed_form([0.0], start, end, a, vmax)
    assert move.length == pytest.approx(length, rel=1e-15)
    assert move.peak_speed == pytest.approx(v, rel=1e-15)
    assert move.accel_time == pytest.approx(ta, rel=1e-15)
    assert move.motion_time == pytest.approx(tm, rel=1e-15)
    assert move.duration == pytest.approx(tm + 0.5, rel=1e-15)
    t = times(ta, tc, tm)
    pos, vel, acc, _ = closed_form(t, start, end, a, vmax)
    p1, v1, a1 = move.sample(t)
    np.testing.assert_allclose(p1, pos, rtol=0, atol=1e-12)
    np.testing.assert_allclose(v1, vel, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(a1, acc)  # exact: the acceleration is piecewise constant
    p2, a2 = np.full((t.size, 3), np.nan), np.full((t.size, 3), np.nan)
    move.sample_into(t, p2, a2)
    np.testing.assert_allclose(p2, pos, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(a2, acc)
    np.testing.assert_allclose(p2, p1, rtol=0, atol=1e-13)  # the runner's fast path is sample()


@pytest.mark.parametrize("case", CASES, ids=list(CASES))
def test_kinematics_are_consistent_and_rest_to_rest(case):
    start, end, a, vmax = CASES[case]
    move = TrapezoidalMove(start, end, a, vmax, dwell=0.0)
    t = np.linspace(0.0, move.motion_time, 20001)
    pos, vel, acc = move.sample(t)
    dt = t[1] - t[0]
    # velocity is the integral of the acceleration, position the integral of the velocity (trapezoid rule)
    np.testing.assert_allclose(vel[-1], np.zeros(3), atol=1e-12)
    np.testing.assert_allclose(np.cumsum(0.5 * (vel[1:] + vel[:-1]) * dt, axis=0)[-1],
                               np.subtract(end, start), atol=1e-6)
    speed = np.linalg.norm(vel, axis=1)
    assert speed.max() <= vmax + 1e-12
    assert np.linalg.norm(acc, axis=1).max() == pytest.approx(a)
    np.testing.assert_allclose(pos[0], start, atol=0)
    np.testing.assert_allclose(pos[-1], end, atol=1e-12)


def test_triangular_profile_peaks_at_sqrt_a_l_in_the_middle():
    move = TrapezoidalMove((0, 0, 0), (2.0, 0, 0), 0.5, 10.0, 0.0)
    assert move.peak_speed == pytest.approx(1.0) and move.motion_time == pytest.approx(4.0)
    p, v, a = move.sample(np.array([2.0 - 1e-9, 2.0]))
    assert a[0, 0] == 0.5 and a[1, 0] == -0.5  # right-continuous: deceleration starts at t_m / 2
    assert p[1, 0] == pytest.approx(1.0) and v[1, 0] == pytest.approx(1.0)


@pytest.mark.parametrize("kw, message", [
    (dict(acceleration=0.0), "acceleration must be a finite number > 0"),
    (dict(cruise_speed=-1.0), "cruise_speed must be a finite number > 0"),
    (dict(dwell=-0.1), "dwell must be a finite number >= 0"),
    (dict(end=(1.0, 2.0, 3.0)), "start and end are the same point"),
])
def test_bad_moves_are_refused(kw, message):
    args = dict(start=(1.0, 2.0, 3.0), end=(2.0, 2.0, 3.0), acceleration=1.0, cruise_speed=1.0, dwell=1.0) | kw
    with pytest.raises(ParameterError, match=message):
        TrapezoidalMove(**args)
