"""A GP's mean has a ceiling (Cauchy–Schwarz in its kernel's Hilbert space), and a maximum of GPs
skips, in the scans of its limits, the components whose ceiling is below the target; every
limit is the same number as with each component evaluated everywhere."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import norm

import surrogate
from surrogate import gp as gp_module
from surrogate_cases import GP_CODING, gp_data

THETA = [np.log(2.0), np.log(0.7), np.log(1.3)]


def _gp(data, response="y"):
    return surrogate.fit(data, ["a", "b"], response, kind="gp", coding=GP_CODING, theta=THETA, optimize=False)


def test_the_mean_and_bound_ceilings_are_above_scikit_learns_mean_and_bound_everywhere():
    rs = _gp(gp_data(60, 3))
    rng = np.random.default_rng(11)
    # the ceiling holds at any input: inside the box, far outside it and at the runs
    X = np.vstack([rng.uniform(-1.0, 1.0, (4000, 2)), rng.uniform(-6.0, 6.0, (4000, 2)), rs.model.X])
    mean, sd = rs.regressor.predict(X, return_std=True)
    assert rs._mean_ceiling() >= mean.max()
    assert rs._mean_ceiling() < mean.max() + 10 * np.std(rs.model.y)  # a bound, and not a vacuous one
    for level in (0.5, 0.95, 0.999):
        bound = mean + norm.ppf(level) * np.sqrt(sd ** 2 + rs._noise_variance())
        assert rs._bound_ceiling(level) >= bound.max()


def _pair(n=60):
    data = gp_data(n, 4)
    data["low"] = 20.0 + 2.0 * data["a"] - 1.5 * data["b"]  # far below the targets everywhere
    data["top"] = np.maximum(data["y"], data["low"])
    return surrogate.fit(data, ["a", "b"], "top", kind="maximum", components=["y", "low"], coding=GP_CODING,
                         component_options={"theta": THETA, "optimize": False})


@pytest.mark.parametrize("confidence", [None, 0.95])
def test_a_component_below_the_target_is_skipped_and_no_limit_moves_by_a_bit(confidence, monkeypatch):
    rs = _pair()
    low = rs.components[1]
    assert low._mean_ceiling() < 52.0 and low._bound_ceiling(1 - 0.05 / 2) < 52.0  # the premise
    bs = np.linspace(-1.0, 3.0, 41)
    rows = {"y": 0, "low": 0}
    real = gp_module.GaussianProcessSurrogate._mean_std

    def counted(self, coded, want_std):
        rows[self.response] += int(np.size(np.broadcast_arrays(*coded)[0]))
        return real(self, coded, want_std)

    def limits():
        for k in rows:
            rows[k] = 0
        with monkeypatch.context() as m:
            m.setattr(gp_module.GaussianProcessSurrogate, "_mean_std", counted)
            out = [rs.limit("a", t, confidence=confidence, b=bs) for t in (52.0, 58.0, 64.0)]
        return out, dict(rows)

    screened, seen = limits()
    monkeypatch.setattr(gp_module.GaussianProcessSurrogate, "_mean_ceiling", lambda self: np.inf)
    exact, seen_exact = limits()
    for a, b in zip(screened, exact):
        assert np.asarray(a.value).tobytes() == np.asarray(b.value).tobytes()
        assert list(np.atleast_1d(a.status)) == list(np.atleast_1d(b.status))
        assert np.asarray(a.predicted).tobytes() == np.asarray(b.predicted).tobytes()
        assert np.asarray(a.bound).tobytes() == np.asarray(b.bound).tobytes()
    # the scans asked the low component for nothing; the polish and the values at the limits did
    assert seen["low"] < 0.1 * seen_exact["low"]
    assert seen["y"] == seen_exact["y"]


def test_a_gp_below_the_target_everywhere_is_feasible_over_the_whole_range_without_a_scan(monkeypatch):
    rs = _gp(gp_data(40, 5))
    target = rs._mean_ceiling() + 1.0
    calls = []
    real = gp_module.GaussianProcessSurrogate._mean_std
    monkeypatch.setattr(gp_module.GaussianProcessSurrogate, "_mean_std",
                        lambda self, coded, want: calls.append(np.size(coded[0])) or real(self, coded, want))
    got = rs.limit("a", target, b=np.linspace(-1.0, 3.0, 9))
    assert list(np.atleast_1d(got.status)) == ["all_feasible"] * 9
    assert np.all(np.asarray(got.value) == 2.0)
    assert sum(calls) <= 9  # the values at the (top) ends alone
