"""The GP kind against the textbook: its predictions, standard deviations and leave-one-out
residuals equal the closed-form kriging formulas of Rasmussen & Williams (2006), worked out
here with numpy from the stored hyperparameters, in *natural* units.

Nothing of scikit-learn is used for the expected values: the Matérn 5/2 kernel (R&W
eq. 4.17) is evaluated on natural distances divided by the surrogate's natural length
scales (``length_scales``), the response is normalised by its own mean and standard
deviation (``normalize_y``), the posterior is R&W eq. 2.25-2.26, and the leave-one-out
residual of run i is the prediction of the other runs at run i with the same
hyperparameters (R&W §5.4.2, by refitting, not by eq. 5.12). A surrogate read back from
its JSON file must obey the same formulas.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import surrogate

CODING = {"a": (0.5, 3.0), "b": (10.0, 50.0)}


def matern52(r):
    s = np.sqrt(5.0) * r
    return (1.0 + s + s * s / 3.0) * np.exp(-s)


def kernel(xa, xb, ell, variance):
    d = (xa[:, None, :] - xb[None, :, :]) / ell
    return variance * matern52(np.sqrt(np.sum(d * d, axis=-1)))


def posterior(X, y, Xs, ell, variance, nugget):
    """Mean and standard deviation of the GP at ``Xs`` (natural units), normalised response."""
    mu, sd = y.mean(), y.std()
    K = kernel(X, X, ell, variance) + nugget * np.eye(len(X))
    ks = kernel(Xs, X, ell, variance)
    alpha = np.linalg.solve(K, (y - mu) / sd)
    mean = mu + sd * ks @ alpha
    var = variance - np.sum(ks * np.linalg.solve(K, ks.T).T, axis=1)
    return mean, sd * np.sqrt(np.maximum(var, 0.0)), (mu, sd)


@pytest.fixture(scope="module")
def gp(tmp_path_factory):
    rng = np.random.default_rng(11)
    a = rng.uniform(*CODING["a"], 24)
    b = rng.uniform(*CODING["b"], 24)
    # a mean far from zero and a spread far from one: the normalisation matters
    y = 900.0 + 60.0 * np.sin(2.0 * a) + 1.5 * b + 0.02 * a * b ** 2
    data = pd.DataFrame({"a": a, "b": b, "y": y})
    rs = surrogate.fit(data, ["a", "b"], "y", kind="gp", coding=CODING, restarts=2)
    path = tmp_path_factory.mktemp("gp") / "gp.json"
    rs.save(path)
    return data, rs, surrogate.load(path)


def _state(rs):
    theta = np.asarray(rs.model.theta)
    ell = np.array([rs.length_scales[f] for f in rs.factors])
    return np.exp(theta[0]), ell, rs.model.nugget


@pytest.mark.parametrize("which", ["fitted", "reloaded"])
def test_gp_predictions_are_the_kriging_formulas_in_natural_units(gp, which):
    data, fitted, back = gp
    rs = fitted if which == "fitted" else back
    variance, ell, nugget = _state(rs)
    X, y = data[["a", "b"]].to_numpy(), data["y"].to_numpy()
    rng = np.random.default_rng(5)
    Xs = np.column_stack([rng.uniform(*CODING["a"], 200), rng.uniform(*CODING["b"], 200)])
    mean, sd, (mu, s) = posterior(X, y, Xs, ell, variance, nugget)
    got = rs.predict(a=Xs[:, 0], b=Xs[:, 1])
    got_sd = rs.predict_std(a=Xs[:, 0], b=Xs[:, 1])
    assert np.max(np.abs(got - mean)) <= 1e-6 * np.ptp(y)
    assert got_sd == pytest.approx(sd, rel=1e-5, abs=1e-9 * s)
    assert rs.stats["y_mean"] == pytest.approx(mu, rel=1e-12)
    assert rs.stats["y_std"] == pytest.approx(s, rel=1e-12)
    # the natural length scales are the coded ones times the half-range
    for f, lo_hi in CODING.items():
        half = 0.5 * (lo_hi[1] - lo_hi[0])
        assert rs.length_scales[f] == pytest.approx(rs.stats["length_scale_coded"][f] * half, rel=1e-12)


def test_gp_leave_one_out_residuals_are_refits_without_the_run(gp):
    data, rs, _ = gp
    variance, ell, nugget = _state(rs)
    X, y = data[["a", "b"]].to_numpy(), data["y"].to_numpy()
    mu, sd = y.mean(), y.std()
    loo = []
    for i in range(len(y)):
        keep = np.arange(len(y)) != i
        K = kernel(X[keep], X[keep], ell, variance) + nugget * np.eye(keep.sum())
        ks = kernel(X[[i]], X[keep], ell, variance)
        # the normalisation is the full data's (R&W eq. 5.12 on normalize_y's scale)
        pred = mu + sd * (ks @ np.linalg.solve(K, (y[keep] - mu) / sd))[0]
        loo.append(y[i] - pred)
    loo = np.array(loo)
    assert rs.stats["loo_rmse"] == pytest.approx(np.sqrt(np.mean(loo ** 2)), rel=1e-5)
    assert rs.stats["loo_max_abs_error"] == pytest.approx(np.max(np.abs(loo)), rel=1e-5)
    sst = np.sum((y - y.mean()) ** 2)
    assert rs.stats["pred_r2"] == pytest.approx(1.0 - np.sum(loo ** 2) / sst, rel=1e-6)


def test_repeated_predictions_are_the_kriging_formulas_in_any_order(gp):
    """The GP keeps its last large predictions for a repeated call (a conservative limit's scan and
    the nominal one's): mean-only, mean-and-std and repeated calls at the same 3,000 points, in
    every order, give the closed-form posterior, and a caller that edits what it got back does not
    change the next answer."""
    data, fitted, _ = gp
    variance, ell, nugget = _state(fitted)
    X, y = data[["a", "b"]].to_numpy(), data["y"].to_numpy()
    rng = np.random.default_rng(8)
    Xs = np.column_stack([rng.uniform(*CODING["a"], 3000), rng.uniform(*CODING["b"], 3000)])
    mean, sd, _ = posterior(X, y, Xs, ell, variance, nugget)
    first_sd = fitted.predict_std(a=Xs[:, 0], b=Xs[:, 1])  # kept with its mean
    got = fitted.predict(a=Xs[:, 0], b=Xs[:, 1])  # answered from what was kept
    assert np.max(np.abs(got - mean)) <= 1e-6 * np.ptp(y)
    # (near a training run the closed form's variance is a difference of near-equal numbers)
    assert first_sd == pytest.approx(sd, rel=1e-5, abs=1e-6 * y.std())
    got[:] = 0.0  # the caller's copy
    again = fitted.predict(a=Xs[:, 0], b=Xs[:, 1])
    assert np.max(np.abs(again - mean)) <= 1e-6 * np.ptp(y)
    # the same numbers, bit for bit, as scikit-learn's own prediction at those coded points
    # (in the chunks the GP predicts in)
    from surrogate import gp as gp_module

    coded = np.column_stack([(Xs[:, i] - np.mean(CODING[f])) / (0.5 * np.ptp(CODING[f]))
                             for i, f in enumerate(["a", "b"])])
    step = gp_module._PREDICT_CHUNK
    parts = [fitted.regressor.predict(coded[a:a + step], return_std=True) for a in range(0, len(coded), step)]
    m_sk, s_sk = (np.concatenate([p[i] for p in parts]) for i in (0, 1))
    assert np.array_equal(again, m_sk) and np.array_equal(fitted.predict_std(a=Xs[:, 0], b=Xs[:, 1]), s_sk)


@pytest.mark.parametrize("rows", [1, 2, 25, 2047, 2048, 2049, 6000])
def test_predictions_are_scikit_learns_bit_for_bit_at_any_call_size(gp, rows):
    """The GP predicts with its own evaluation of scikit-learn's posterior (no per-call input
    checks) in chunks of ``gp._PREDICT_CHUNK`` rows: each chunk's numbers are scikit-learn's
    ``predict`` of that chunk to the last bit, at every call size, at the training runs
    themselves (where rounding can make the variance negative and both set it to 0) and far
    outside the coded cube. (A row's last bits can depend on the rows it is computed with, in
    scikit-learn too: BLAS takes other paths for other shapes; one call at once agrees to 1e-12 in the mean.)"""
    from surrogate import gp as gp_module

    _, fitted, back = gp
    rng = np.random.default_rng(rows)
    coded = rng.uniform(-3.0, 3.0, (rows, 2))
    coded[: min(rows, len(fitted.model.X))] = fitted.model.X[: min(rows, len(fitted.model.X))]
    step = gp_module._PREDICT_CHUNK
    parts = [fitted.regressor.predict(coded[a:a + step], return_std=True) for a in range(0, rows, step)]
    m_sk, s_sk = (np.concatenate([p[i] for p in parts]) for i in (0, 1))
    m_all, s_all = fitted.regressor.predict(coded, return_std=True)
    for rs in (fitted, back):
        rs._recent.clear()
        mean, std = rs._mean_std([coded[:, 0], coded[:, 1]], True)
        assert np.array_equal(mean, m_sk) and np.array_equal(std, s_sk)
        rs._recent.clear()
        assert np.array_equal(rs._mean_std([coded[:, 0], coded[:, 1]], False)[0], m_sk)
        assert np.max(np.abs(mean - m_all)) <= 1e-12 * np.max(np.abs(m_all))
        # at a training run the variance is a difference of near-equal numbers: its square root
        # carries about sqrt(eps) of the signal's scale
        assert np.max(np.abs(std - s_all)) <= 1e-7 * rs.stats["y_std"]


# ------------------------------------------------------------------ a non-default nugget
# With the default nugget (1e-8) the noise term vanishes beside the posterior variance; with
# 0.05 (of the normalised response's variance) it is the prediction interval's largest part
# near the runs. Kriging with a nugget: Var[y_new] = s² (k(x, x) - k*ᵀ (K + nugget I)⁻¹ k*)
# + nugget s², s the response's standard deviation (normalize_y), in the response's units².
NUGGET = 0.05


@pytest.fixture(scope="module")
def noisy_gp():
    rng = np.random.default_rng(23)
    a = rng.uniform(*CODING["a"], 20)
    b = rng.uniform(*CODING["b"], 20)
    # falls with a (for side="lower"), a spread far from one: y_std and y_std² differ
    y = 400.0 - 90.0 * a + 0.8 * b + 12.0 * np.sin(3.0 * a) + 3.0 * rng.standard_normal(20)
    data = pd.DataFrame({"a": a, "b": b, "y": y})
    rs = surrogate.fit(data, ["a", "b"], "y", kind="gp", coding=CODING, restarts=1, nugget=NUGGET)
    return data, rs


def _noisy_posterior(data, rs, a, b):
    variance, ell, nugget = _state(rs)
    assert nugget == NUGGET
    X, y = data[["a", "b"]].to_numpy(), data["y"].to_numpy()
    Xs = np.column_stack(np.broadcast_arrays(np.asarray(a, float), np.asarray(b, float)))
    mean, sd, (_, s) = posterior(X, y, Xs, ell, variance, nugget)
    return mean, sd, np.sqrt(sd ** 2 + nugget * s ** 2)


def test_prediction_interval_adds_the_nugget_times_the_response_variance(noisy_gp):
    from scipy import stats

    data, rs = noisy_gp
    rng = np.random.default_rng(4)
    a, b = rng.uniform(*CODING["a"], 50), rng.uniform(*CODING["b"], 50)
    mean, sd, sd_new = _noisy_posterior(data, rs, a, b)
    for level in (0.9, 0.95):
        z = stats.norm.ppf(0.5 + 0.5 * level)
        lo, hi = rs.predict_interval(kind="prediction", level=level, a=a, b=b)
        np.testing.assert_allclose(lo, mean - z * sd_new, rtol=1e-7)
        np.testing.assert_allclose(hi, mean + z * sd_new, rtol=1e-7)
        clo, chi = rs.predict_interval(kind="confidence", level=level, a=a, b=b)
        np.testing.assert_allclose(chi - clo, 2 * z * sd, rtol=1e-5)
    # the premise: the noise term is a large part of the interval here
    assert np.median(sd_new / sd) > 1.2


def test_signal_std_is_the_prior_standard_deviation_far_from_every_run(noisy_gp, gp):
    # far from the runs the kriging posterior is the prior: its standard deviation is the
    # signal's, s sqrt(sigma_f²), in the response's units
    for data, rs in (noisy_gp, gp[:2]):
        far = rs.predict_std(a=CODING["a"][1] + 1e4, b=CODING["b"][1] + 1e5)
        variance, _, _ = _state(rs)
        assert rs.stats["signal_std"] == pytest.approx(float(far), rel=1e-9)
        assert rs.stats["signal_std"] == pytest.approx(data["y"].std(ddof=0) * np.sqrt(variance), rel=1e-12)
    # and it is a standard deviation: ten times the response, ten times the signal_std
    data, rs = noisy_gp
    tenfold = surrogate.fit(data.assign(y=10.0 * data["y"]), ["a", "b"], "y", kind="gp", coding=CODING,
                            restarts=0, nugget=NUGGET, theta=rs.model.theta.tolist(), optimize=False)
    assert tenfold.stats["signal_std"] == pytest.approx(10.0 * rs.stats["signal_std"], rel=1e-9)


def test_lower_conservative_limit_is_a_dense_scan_of_the_kriging_bound(noisy_gp):
    """side="lower" with confidence=0.95: the smallest a from which mean + z(0.95)
    sqrt(sd² + nugget s²) stays at or below the target all the way to the high end, scanned on
    20,001 points with the formulas above."""
    from scipy import stats

    data, rs = noisy_gp
    b = 40.0
    grid = np.linspace(*CODING["a"], 20001)
    mean, _, sd_new = _noisy_posterior(data, rs, grid, b)
    target = float(np.interp(1.8, grid, mean))  # the mean crosses it inside the range
    ok = mean + stats.norm.ppf(0.95) * sd_new <= target
    assert not ok[0] and ok[-1]
    j = len(ok) - int(np.argmin(ok[::-1]))  # the first point of the feasible stretch at the high end
    lim = rs.limit("a", target=target, side="lower", confidence=0.95, b=b)
    assert lim.status == "inside"
    assert grid[j - 1] - 1e-9 <= lim.value <= grid[j] + 1e-9
    assert lim.value > rs.limit("a", target=target, side="lower", b=b).value  # on the safe side
