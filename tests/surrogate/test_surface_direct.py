"""The quadratic kind's predictions, intervals and bound against statsmodels' OLS of the same
coded model, fitted in each test's body: the fitted mean, the standard error of the mean
(``get_prediction().se_mean``), the confidence and prediction intervals
(``summary_frame``), the one-sided bound (the mean plus the one-sided t quantile of a new
run's standard error), and the log and Box-Cox transforms (scipy's ``boxcox``/``inv_boxcox``
of a regression on the transformed response).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import statsmodels.api as sm
from scipy import special, stats

import surrogate
from surrogate.errors import SurrogateError

CODING = {"a": (10.0, 20.0), "b": (0.0, 4.0), "c": (-2.0, 2.0)}


def _data(n=30, seed=5, positive=False):
    rng = np.random.default_rng(seed)
    d = pd.DataFrame({f: rng.uniform(*CODING[f], n) for f in CODING})
    u = {f: (d[f] - np.mean(CODING[f])) / (0.5 * np.ptp(CODING[f])) for f in CODING}
    y = (20.0 + 3.0 * u["a"] - 2.0 * u["b"] + 1.5 * u["c"] + 1.2 * u["a"] * u["b"] - 0.8 * u["b"] * u["c"]
         + 0.5 * u["a"] * u["c"] + 2.5 * u["a"] ** 2 - 1.0 * u["b"] ** 2 + 0.7 * u["c"] ** 2
         + 0.6 * rng.standard_normal(n))
    d["y"] = np.exp(y / 10.0) if positive else y
    return d


def _design(d):
    """The full quadratic's columns in coded units: 1, linear, two-factor products, squares."""
    u = [(d[f].to_numpy() - np.mean(CODING[f])) / (0.5 * np.ptp(CODING[f])) for f in CODING]
    cols = [np.ones(len(d))] + u + [u[i] * u[j] for i in range(3) for j in range(i + 1, 3)] + [x * x for x in u]
    return np.column_stack(cols)


def _new(n=25, seed=8):
    rng = np.random.default_rng(seed)
    return pd.DataFrame({f: rng.uniform(*CODING[f], n) for f in CODING})


def _coded(new):
    return [(new[f].to_numpy() - np.mean(CODING[f])) / (0.5 * np.ptp(CODING[f])) for f in CODING]


def test_predictions_and_standard_errors_are_ols_of_the_coded_quadratic():
    d = _data()
    rs = surrogate.fit(d, list(CODING), "y", coding=CODING)
    ols = sm.OLS(d["y"].to_numpy(), _design(d)).fit()
    new = _new()
    pred = ols.get_prediction(_design(new))
    assert rs.predict(**{f: new[f] for f in CODING}) == pytest.approx(pred.predicted_mean, rel=1e-10)
    assert rs.predict_std(**{f: new[f] for f in CODING}) == pytest.approx(pred.se_mean, rel=1e-8)
    assert rs.scale == pytest.approx(ols.scale, rel=1e-10) and rs.df_resid == ols.df_resid
    # a single point and a grid broadcast like the inputs
    one = rs.predict(**{f: float(new[f][0]) for f in CODING})
    assert float(one) == pytest.approx(pred.predicted_mean[0], rel=1e-10)
    grid = rs.predict(a=np.array([[12.0], [18.0]]), b=np.array([[1.0, 3.0]]), c=0.5)
    assert grid.shape == (2, 2)
    g = pd.DataFrame({"a": [12.0, 12.0, 18.0, 18.0], "b": [1.0, 3.0, 1.0, 3.0], "c": [0.5] * 4})
    assert grid.ravel() == pytest.approx(ols.predict(_design(g)), rel=1e-10)


@pytest.mark.parametrize("level", [0.9, 0.95])
def test_intervals_and_the_bound_are_statsmodels_t_intervals(level):
    d = _data()
    rs = surrogate.fit(d, list(CODING), "y", coding=CODING)
    ols = sm.OLS(d["y"].to_numpy(), _design(d)).fit()
    new = _new()
    frame = ols.get_prediction(_design(new)).summary_frame(alpha=1.0 - level)
    at = {f: new[f] for f in CODING}
    lo, hi = rs.predict_interval(kind="confidence", level=level, **at)
    assert lo == pytest.approx(frame.mean_ci_lower, rel=1e-9) and hi == pytest.approx(frame.mean_ci_upper, rel=1e-9)
    lo, hi = rs.predict_interval(kind="prediction", level=level, **at)
    assert lo == pytest.approx(frame.obs_ci_lower, rel=1e-9) and hi == pytest.approx(frame.obs_ci_upper, rel=1e-9)
    # one-sided upper bound of a new run: mean + t(level, df) * sqrt(se_mean² + s²)
    se_new = np.sqrt(frame.mean_se ** 2 + ols.scale)
    want = frame["mean"] + stats.t.ppf(level, ols.df_resid) * se_new
    assert rs._bound(_coded(new), level) == pytest.approx(want.to_numpy(), rel=1e-9)


def test_a_log_surface_is_ols_of_the_log_response_transformed_back():
    d = _data(positive=True)
    rs = surrogate.fit(d, list(CODING), "y", coding=CODING, transform="log")
    ols = sm.OLS(np.log(d["y"].to_numpy()), _design(d)).fit()
    new = _new()
    at = {f: new[f] for f in CODING}
    assert rs.predict(**at) == pytest.approx(np.exp(ols.predict(_design(new))), rel=1e-9)
    frame = ols.get_prediction(_design(new)).summary_frame(alpha=0.05)
    lo, hi = rs.predict_interval(kind="prediction", level=0.95, **at)
    assert lo == pytest.approx(np.exp(frame.obs_ci_lower), rel=1e-9)
    assert hi == pytest.approx(np.exp(frame.obs_ci_upper), rel=1e-9)
    se_new = np.sqrt(frame.mean_se ** 2 + ols.scale)
    want = np.exp(frame["mean"] + stats.t.ppf(0.9, ols.df_resid) * se_new)
    assert rs._bound(_coded(new), 0.9) == pytest.approx(want.to_numpy(), rel=1e-9)
    assert rs._forward(np.array([1.0, np.e])) == pytest.approx([0.0, 1.0])
    with pytest.raises(SurrogateError, match="log transform: use predict_interval"):
        rs.predict_std(**at)


def test_a_boxcox_surface_is_ols_of_the_transformed_response_transformed_back():
    d = _data(positive=True)
    rs = surrogate.fit(d, list(CODING), "y", coding=CODING, transform="boxcox")
    lam = rs.boxcox_lambda
    assert lam is not None and abs(lam) > 1e-3  # not the log
    ols = sm.OLS(special.boxcox(d["y"].to_numpy(), lam), _design(d)).fit()
    new = _new()
    at = {f: new[f] for f in CODING}
    assert rs.predict(**at) == pytest.approx(special.inv_boxcox(ols.predict(_design(new)), lam), rel=1e-9)
    frame = ols.get_prediction(_design(new)).summary_frame(alpha=0.1)
    lo, hi = rs.predict_interval(kind="confidence", level=0.9, **at)
    assert lo == pytest.approx(special.inv_boxcox(frame.mean_ci_lower.to_numpy(), lam), rel=1e-9)
    assert hi == pytest.approx(special.inv_boxcox(frame.mean_ci_upper.to_numpy(), lam), rel=1e-9)
    y = np.array([0.5, 2.0])
    assert rs._forward(y) == pytest.approx((y ** lam - 1.0) / lam, rel=1e-12)
    assert rs._inverse(rs._forward(y)) == pytest.approx(y, rel=1e-12)


def test_without_residual_degrees_of_freedom_there_are_no_intervals_or_bounds():
    from dataclasses import replace

    d = _data()
    fitted = surrogate.fit(d, list(CODING), "y", coding=CODING)
    # a state with no residual degrees of freedom (fit refuses to make one; a file could hold it)
    rs = type(fitted)(fitted.info, replace(fitted.model, df_resid=0))
    with pytest.raises(SurrogateError, match="^no residual degrees of freedom: intervals cannot be computed$"):
        rs.predict_interval(kind="confidence", a=15.0, b=2.0, c=0.0)
    with pytest.raises(SurrogateError,
                       match="^no residual degrees of freedom: a prediction bound cannot be computed$"):
        rs._bound(_coded(_new(2)), 0.95)
    assert float(rs.predict(a=15.0, b=2.0, c=0.0)) == float(fitted.predict(a=15.0, b=2.0, c=0.0))


def test_the_terms_are_the_monomials_of_their_exponents():
    d = _data()
    rs = surrogate.fit(d, list(CODING), "y", coding=CODING)
    new = _new(7)
    u = _coded(new)
    cols = rs._terms_at(u)
    for row, col in zip(rs.exponents, cols):
        want = np.prod([ui ** e for ui, e in zip(u, row)], axis=0)
        assert np.broadcast_to(col, want.shape) == pytest.approx(want, rel=1e-14, abs=1e-15)
    # leaving out a factor drops it from every monomial (the inversion's coefficients in it)
    for row, col in zip(rs.exponents, rs._terms_at(u, skip=1)):
        want = np.prod([ui ** e for i, (ui, e) in enumerate(zip(u, row)) if i != 1], axis=0)
        assert np.broadcast_to(col, np.shape(u[0])) == pytest.approx(np.broadcast_to(want, np.shape(u[0])), rel=1e-14)
    # the variance of the fit is x' C x, never negative
    X = np.column_stack([np.broadcast_to(c, u[0].shape) for c in cols])
    v = np.einsum("ij,jk,ik->i", X, rs.cov_params, X)
    assert rs._variance_of_fit(u) == pytest.approx(v, rel=1e-12)


def _blocked():
    d = _data(n=36, seed=13)
    d["blk"] = np.where(np.arange(len(d)) % 2 == 0, "B1", "B2")
    d.loc[d.blk == "B2", "y"] += 3.0  # block B2 runs 3 higher
    return d


def test_a_block_is_the_ols_fit_with_that_blocks_dummy():
    d = _blocked()
    rs = surrogate.fit(d, list(CODING), "y", coding=CODING, block="blk")
    dummy = (d.blk == "B2").to_numpy(float)
    ols = sm.OLS(d["y"].to_numpy(), np.column_stack([_design(d), dummy])).fit()
    new = _new(6)
    at = {f: new[f] for f in CODING}
    for level, w in (("B1", 0.0), ("B2", 1.0), (None, 0.5)):
        b = rs.at_block(level)
        X = np.column_stack([_design(new), np.full(len(new), w)])
        pred = ols.get_prediction(X)
        assert b.predict(**at) == pytest.approx(pred.predicted_mean, rel=1e-10)
        assert b.predict_std(**at) == pytest.approx(pred.se_mean, rel=1e-8)
        # which block it predicts at is part of its state, and a block of a block is that block
        assert b.blocks["at"] == level
        assert b.at_block("B2").predict(**at) == pytest.approx(rs.at_block("B2").predict(**at), rel=1e-12)
        # the canonical record and the fitted state agree on the prediction at the stationary point
        xs = b.canonical["stationary_natural"]
        assert b.model.canonical["predicted"] == b.canonical["predicted"] == pytest.approx(float(b.predict(**xs)))
    assert rs.at_block("B2").canonical["predicted"] - rs.at_block("B1").canonical["predicted"] == pytest.approx(
        ols.params[-1], rel=1e-9)


def test_a_block_keeps_the_surfaces_validation_and_limit_checks():
    d = _blocked()
    rs = surrogate.fit(d, list(CODING), "y", coding=CODING, block="blk")
    held = _blocked().iloc[:8]
    rs.validate(held)
    rs.limit_check = [{"a": 15.0, "true_limit": 1.0}]
    b = rs.at_block("B1")
    assert b.validation == rs.validation and b.validation is not None
    assert b.limit_check == rs.limit_check


def test_an_unblocked_surface_has_no_block_to_predict_at():
    rs = surrogate.fit(_data(), list(CODING), "y", coding=CODING)
    with pytest.raises(SurrogateError, match=r"^this surface was fitted without blocks \(fit\(\.\.\., block=COLUMN\)\)$"):
        rs.at_block("B1")


def test_one_residual_degree_of_freedom_is_enough_for_intervals():
    d = _data(n=11, seed=2)  # ten terms, eleven runs
    rs = surrogate.fit(d, list(CODING), "y", coding=CODING)
    assert rs.df_resid == 1
    ols = sm.OLS(d["y"].to_numpy(), _design(d)).fit()
    new = _new(4)
    frame = ols.get_prediction(_design(new)).summary_frame(alpha=0.05)
    lo, hi = rs.predict_interval(kind="prediction", level=0.95, **{f: new[f] for f in CODING})
    assert lo == pytest.approx(frame.obs_ci_lower, rel=1e-7) and hi == pytest.approx(frame.obs_ci_upper, rel=1e-7)
    want = frame["mean"] + stats.t.ppf(0.95, 1) * np.sqrt(frame.mean_se ** 2 + ols.scale)
    assert rs._bound(_coded(new), 0.95) == pytest.approx(want.to_numpy(), rel=1e-7)


def test_predictions_are_float_arrays():
    rs = surrogate.fit(_data(), list(CODING), "y", coding=CODING)
    new = _new(5)
    assert rs.predict(**{f: new[f] for f in CODING}).dtype == np.float64
    assert np.asarray(rs.predict(a=15.0, b=1.0, c=0.0)).dtype == np.float64


def test_the_canonical_analysis_on_call_is_the_closed_form_stationary_point():
    d = _data()
    rs = surrogate.fit(d, list(CODING), "y", coding=CODING)
    beta = sm.OLS(d["y"].to_numpy(), _design(d)).fit().params
    # coded model: b0 + b'x + x'Bx, with B's diagonal the squares and half the products off it
    b = beta[1:4]
    B = np.diag(beta[7:10])
    for (i, j), v in zip([(0, 1), (0, 2), (1, 2)], beta[4:7]):
        B[i, j] = B[j, i] = 0.5 * v
    xs = -0.5 * np.linalg.solve(B, b)
    can = rs.canonical(threshold=0.0)
    assert can.stationary_coded.to_numpy() == pytest.approx(xs, rel=1e-8, abs=1e-10)
    assert sorted(can.eigenvalues) == pytest.approx(sorted(np.linalg.eigvalsh(B)), rel=1e-8)


def test_backward_elimination_is_recorded_with_the_terms_it_removed():
    d = _data()
    d["y"] = 5.0 + 3.0 * (d["a"] - 15.0) / 5.0 + 0.3 * np.random.default_rng(1).standard_normal(len(d))
    rs = surrogate.fit(d, list(CODING), "y", coding=CODING, reduce=True)
    assert rs.reduction == rs.model.reduction
    removed = [r["term"] for r in rs.reduction["removed"]]
    assert rs.terms == ["Intercept", "a"] and sorted(removed) == sorted(
        ["b", "c", "a*b", "a*c", "b*c", "a^2", "b^2", "c^2"])
    # the first term dropped is the least significant of the full fit's removable ones (no main
    # effect while a product or square of it stays), with statsmodels' p-value
    names = ["a", "b", "c", "a*b", "a*c", "b*c", "a^2", "b^2", "c^2"]
    p = dict(zip(names, sm.OLS(d["y"].to_numpy(), _design(d)).fit().pvalues[1:]))
    first = rs.reduction["removed"][0]
    assert first["term"] == max(names[3:], key=p.get)
    assert first["p_value"] == pytest.approx(p[first["term"]], rel=1e-8)
