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


def _screened_and_exact(ask, monkeypatch):
    """``ask()`` with the GPs' ceilings, then without (every component evaluated everywhere): each
    answer, and the rows of inputs each component's posterior was asked for."""
    rows = {"y": 0, "low": 0}
    real = gp_module.GaussianProcessSurrogate._mean_std

    def counted(self, coded, want_std):
        rows[self.response] += int(np.size(np.broadcast_arrays(*coded)[0]))
        return real(self, coded, want_std)

    def run():
        for k in rows:
            rows[k] = 0
        with monkeypatch.context() as m:
            m.setattr(gp_module.GaussianProcessSurrogate, "_mean_std", counted)
            out = ask()
        return out, dict(rows)

    screened, seen = run()
    with monkeypatch.context() as m:
        m.setattr(gp_module.GaussianProcessSurrogate, "_mean_ceiling", lambda self: np.inf)
        exact, seen_exact = run()
    return screened, seen, exact, seen_exact


@pytest.mark.parametrize("confidence", [None, 0.95])
def test_a_component_below_the_target_is_skipped_and_no_limit_moves_by_a_bit(confidence, monkeypatch):
    rs = _pair()
    low = rs.components[1]
    assert low._mean_ceiling() < 52.0 and low._bound_ceiling(1 - 0.05 / 2) < 52.0  # the premise
    bs = np.linspace(-1.0, 3.0, 41)
    screened, seen, exact, seen_exact = _screened_and_exact(
        lambda: [rs.limit("a", t, confidence=confidence, b=bs) for t in (52.0, 58.0, 64.0)], monkeypatch)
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


@pytest.mark.parametrize("n", [60, 400])  # below and above gp.SCREEN_RUNS (the subset's sd too)
@pytest.mark.parametrize("what", ["prediction", "bound"])
def test_a_screened_value_is_the_exact_one_or_lies_between_it_and_the_target_less_the_margin(n, what):
    """The contract a sign-reading scan relies on, row by row, for targets all around the values and
    the ceilings (some a fraction of the margin from a ceiling): the exact value wherever that
    exceeds the target; elsewhere the exact value or one at least as large, below the target by
    gp.SCREEN_MARGIN of the response's scale. Shapes follow the broadcast of inputs and targets."""
    rs = _gp(gp_data(n, 8))
    rng = np.random.default_rng(n)
    coded = [rng.uniform(-1.0, 1.0, (40, 75)), rng.uniform(-1.0, 1.0, (40, 75))]
    scale = float(np.ravel(rs.posterior.y_std)[0])
    margin = gp_module.SCREEN_MARGIN * scale
    if what == "prediction":
        exact, ceiling = rs._predict(coded), rs._mean_ceiling()
        screened = lambda t: rs._screened_predict(coded, t)  # noqa: E731
    else:
        exact, ceiling = rs._bound(coded, 0.95), rs._bound_ceiling(0.95)
        screened = lambda t: rs._screened_bound(coded, 0.95, t)  # noqa: E731
    t = exact + rng.normal(0.0, 0.5 * np.std(exact), exact.shape)
    t[:5] = ceiling + margin * np.array([-2.0, -0.5, 0.5, 0.9, 1.5])[:, None]  # about the ceiling's margin
    got = screened(t)
    assert got.shape == exact.shape
    # "the exact value": the same but for the rounding of a prediction made on other rows at once
    same = np.isclose(got, exact, rtol=1e-12, atol=1e-12 * scale)
    other = ~same
    assert other.any() and same.any()  # both kinds of row occur
    assert np.all(same[exact > t])
    assert np.all(got[other] >= exact[other]) and np.all(got[other] <= t[other] - margin)
    # a ceiling more than the margin below the target is taken; one less than it below is not (and
    # the row gets the exact value, or over SCREEN_RUNS runs the subset's bound, far below there)
    assert np.all(got[4] == ceiling)
    if what == "prediction" or n <= gp_module.SCREEN_RUNS:
        assert np.all(same[:4])
    else:
        assert np.all(got[:4] < ceiling) and np.all(got[:4] >= exact[:4])
    if what == "bound" and n > gp_module.SCREEN_RUNS:
        # the rows neither exact nor the ceiling hold the bound widened to the subset's sd, exactly
        rs._screened_bound(coded, 0.95, t)
        widened = (rs._predict(coded) + norm.ppf(0.95) * np.sqrt(
            rs._subset_std(np.stack([c.ravel() for c in coded], axis=1)).reshape(t.shape) ** 2
            + rs._noise_variance()))
        mid = other & (got != ceiling)
        assert mid.any() and np.allclose(got[mid], widened[mid], rtol=1e-12, atol=1e-12 * scale)
    # one target for every row broadcasts as well
    one = float(np.median(exact))
    assert np.array_equal(screened(one) > one, exact > one)


def test_a_bound_below_the_median_level_is_never_screened():
    rs = _gp(gp_data(400, 9))
    coded = [np.linspace(-1.0, 1.0, 50), np.zeros(50)]
    t = np.full(50, 1e6)  # every ceiling far below: a screened value would show
    assert rs._screened_bound(coded, 0.3, t).tobytes() == rs._bound(coded, 0.3).tobytes()


def test_the_ceilings_are_their_closed_forms_from_scikit_learns_fitted_regressor():
    """y_mean + y_std sqrt(c αᵀKα) with scikit-learn's own kernel matrix, weights and normalisation,
    and the bound's: plus Φ⁻¹(level) sqrt(c y_std² + nugget y_std²) (the prior's predictive sd)."""
    rs = _gp(gp_data(60, 3))
    gpr = rs.regressor
    K = gpr.kernel_(gpr.X_train_)  # without the nugget
    a = gpr.alpha_.ravel()
    c = gpr.kernel_.k1.constant_value
    s, m = float(np.ravel(gpr._y_train_std)[0]), float(np.ravel(gpr._y_train_mean)[0])
    ceiling = m + s * np.sqrt(c * (a @ K @ a))
    assert rs._mean_ceiling() == pytest.approx(ceiling, rel=1e-12)
    for level in (0.5, 0.9, 0.975):
        want = ceiling + norm.ppf(level) * np.sqrt(c * s ** 2 + rs.model.nugget * s ** 2)
        assert rs._bound_ceiling(level) == pytest.approx(want, rel=1e-12)


@pytest.mark.parametrize("what", ["prediction", "bound"])
def test_the_maximums_screened_value_has_the_largest_components_sign(what):
    """Row by row: the exact largest value wherever that exceeds the target; elsewhere at least it
    and still at most the target (the skipped components stand in at their ceilings)."""
    rs = _pair()
    rng = np.random.default_rng(2)
    coded = [rng.uniform(-1.0, 1.0, (30, 50)), rng.uniform(-1.0, 1.0, (30, 50))]
    if what == "prediction":
        exact = rs._predict(coded)
        screened = lambda t: rs._screened_predict(coded, t)  # noqa: E731
    else:
        exact = rs._bound(coded, 0.95)
        screened = lambda t: rs._screened_bound(coded, 0.95, t)  # noqa: E731
    t = exact + rng.normal(0.0, 0.5 * np.std(exact), exact.shape)
    got = screened(t)
    assert got.shape == exact.shape
    above = exact > t
    assert above.any() and (~above).any()
    assert np.allclose(got[above], exact[above], rtol=1e-12, atol=0.0)
    assert np.all(got[~above] <= t[~above]) and np.all(got >= exact - 1e-12 * np.abs(exact))


def test_a_window_is_the_same_numbers_with_the_component_below_the_target_skipped(monkeypatch):
    rs = _pair()
    bs = np.linspace(-1.0, 3.0, 41)
    screened, seen, exact, seen_exact = _screened_and_exact(
        lambda: [rs.window("a", t, b=bs) for t in (52.0, 58.0, 64.0)], monkeypatch)
    for a, b in zip(screened, exact):
        assert np.asarray(a.intervals).tobytes() == np.asarray(b.intervals).tobytes()
        assert list(np.atleast_1d(a.status)) == list(np.atleast_1d(b.status))
    assert seen["low"] == 0 < seen_exact["low"] and seen["y"] == seen_exact["y"]
