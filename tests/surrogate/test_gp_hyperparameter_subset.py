"""The GP kind over many runs: hyperparameters optimised on a space-filling subset, the GP
conditioned on every run (``hyperparameter_runs``), checked against scikit-learn's own
``GaussianProcessRegressor`` built here from its documented kernel, and the subset against
the farthest-point (Gonzalez 1985) covering bound; below the bound a fit is the plain fit.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import ConstantKernel, Matern

import surrogate
from surrogate.errors import SurrogateError
from surrogate_cases import GP_CODING, gp_coded, gp_data
from surrogate.gp import HYPERPARAMETER_RUNS, SCOUT_RUNS, space_filling_subset

CODING = GP_CODING
NUGGET = 1e-8


def _data(n, seed=5):
    return gp_data(n, seed)


def _kernel(theta=None):
    # docs/surrogate.md's kernel: C * Matern(nu=5/2), ARD, signal variance 1e-3..1e3, length 1e-2..1e2
    k = ConstantKernel(1.0, (1e-3, 1e3)) * Matern(length_scale=np.ones(2), length_scale_bounds=(1e-2, 1e2),
                                                  nu=2.5)
    return k if theta is None else k.clone_with_theta(np.asarray(theta, dtype=float))


@pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")
def test_a_subset_fitted_gp_is_sklearns_optimum_on_the_subset_conditioned_on_every_run(tmp_path):
    data = _data(60)
    rs = surrogate.fit(data, ["a", "b"], "y", kind="gp", coding=CODING, restarts=1, hyperparameter_runs=20)
    X, y = gp_coded(data), data["y"].to_numpy()
    sub = space_filling_subset(X, y, 20)
    # the hyperparameters: scikit-learn's own optimum of the likelihood of the 20 runs, same starts
    own = GaussianProcessRegressor(kernel=_kernel(), alpha=NUGGET, normalize_y=True, n_restarts_optimizer=1,
                                   random_state=0).fit(X[sub], y[sub])
    np.testing.assert_allclose(rs.model.theta, own.kernel_.theta, rtol=1e-12, atol=1e-12)
    # the GP: scikit-learn's regressor with those hyperparameters, optimiser off, on all 60 runs
    full = GaussianProcessRegressor(kernel=_kernel(rs.model.theta), alpha=NUGGET, normalize_y=True,
                                    optimizer=None).fit(X, y)
    Xs = np.random.default_rng(1).uniform(-1.0, 1.0, (300, 2))
    mean, std = full.predict(Xs, return_std=True)
    np.testing.assert_allclose(rs.predict(a=1.0 + Xs[:, 0], b=1.0 + 2.0 * Xs[:, 1]), mean, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(rs.predict_std(a=1.0 + Xs[:, 0], b=1.0 + 2.0 * Xs[:, 1]), std, rtol=1e-12,
                               atol=1e-12)
    assert rs.model.log_marginal_likelihood == pytest.approx(full.log_marginal_likelihood_value_, rel=1e-12)
    # it interpolates every run, not only the subset's
    np.testing.assert_allclose(rs.predict(a=data["a"], b=data["b"]), y, atol=1e-4)
    # the record says where the hyperparameters came from, and keeps it through the file
    assert rs.stats["n"] == 60 and rs.stats["hyperparameter_runs"] == 20
    assert "20 space-filling runs of 60" in rs.summary()
    back = surrogate.load(_saved(rs, tmp_path))
    assert back.stats["hyperparameter_runs"] == 20
    np.testing.assert_array_equal(back.predict(a=data["a"], b=data["b"]), rs.predict(a=data["a"], b=data["b"]))


@pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")
def test_starts_on_the_subsets_first_runs_find_the_optimum_of_every_start_on_the_subset():
    data = _data(HYPERPARAMETER_RUNS + 50, seed=11)
    rs = surrogate.fit(data, ["a", "b"], "y", kind="gp", coding=CODING)
    X, y = gp_coded(data), data["y"].to_numpy()
    sub = space_filling_subset(X, y, HYPERPARAMETER_RUNS)
    # the recipe, with scikit-learn's own regressor: every start on the subset's first SCOUT_RUNS
    # runs, then one optimisation on the whole subset from the best of them
    scout = GaussianProcessRegressor(kernel=_kernel(), alpha=NUGGET, normalize_y=True, n_restarts_optimizer=5,
                                     random_state=0).fit(X[sub[:SCOUT_RUNS]], y[sub[:SCOUT_RUNS]])
    polish = GaussianProcessRegressor(kernel=_kernel(scout.kernel_.theta), alpha=NUGGET, normalize_y=True,
                                      n_restarts_optimizer=0).fit(X[sub], y[sub])
    np.testing.assert_allclose(rs.model.theta, polish.kernel_.theta, rtol=1e-12, atol=1e-12)
    # and what it is for: the likelihood of the whole subset is as high as with every start on all of it
    every = GaussianProcessRegressor(kernel=_kernel(), alpha=NUGGET, normalize_y=True, n_restarts_optimizer=5,
                                     random_state=0).fit(X[sub], y[sub])
    best = every.log_marginal_likelihood_value_
    assert every.log_marginal_likelihood(rs.model.theta) >= best - 1e-6 * abs(best)
    assert f"optimiser starts on {SCOUT_RUNS} space-filling runs" in rs.summary()


def _saved(rs, tmp_path):
    path = tmp_path / "gp.json"
    rs.save(path)
    return path


@pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")
def test_below_the_bound_a_fit_is_the_plain_fit_bit_for_bit():
    data = _data(40)
    assert len(data) < HYPERPARAMETER_RUNS
    default = surrogate.fit(data, ["a", "b"], "y", kind="gp", coding=CODING, restarts=1)
    every = surrogate.fit(data, ["a", "b"], "y", kind="gp", coding=CODING, restarts=1, hyperparameter_runs=0)
    at = surrogate.fit(data, ["a", "b"], "y", kind="gp", coding=CODING, restarts=1, hyperparameter_runs=40)
    for rs in (every, at):
        assert rs.model.theta.tobytes() == default.model.theta.tobytes()
        assert rs.stats == default.stats
    assert "hyperparameter_runs" not in default.stats
    # and it is scikit-learn's optimum on every run
    own = GaussianProcessRegressor(kernel=_kernel(), alpha=NUGGET, normalize_y=True, n_restarts_optimizer=1,
                                   random_state=0).fit(gp_coded(data), data["y"].to_numpy())
    assert default.model.theta.tobytes() == np.asarray(own.kernel_.theta, dtype=float).tobytes()


def test_the_subset_is_space_filling_and_independent_of_the_runs_order():
    rng = np.random.default_rng(7)
    X = rng.uniform(-1.0, 1.0, (400, 3))
    X[200:210] = X[0]  # repeated inputs (the response differs): counted once until all else is taken
    y = rng.normal(size=400)
    m = 50
    sub = space_filling_subset(X, y, m)
    assert len(set(sub.tolist())) == m
    chosen = X[sub]
    assert len(np.unique(chosen, axis=0)) == m  # distinct inputs
    # Gonzalez's bound: every run is within the smallest separation of the chosen ones of one of
    # them (so the covering radius is at most twice the best any m runs achieve)
    sep = np.linalg.norm(chosen[:, None] - chosen[None], axis=2)
    sep = sep[~np.eye(m, dtype=bool)].min()
    cover = np.linalg.norm(X[:, None] - chosen[None], axis=2).min(axis=1).max()
    assert cover <= sep + 1e-12
    # the same runs, in the same order, whatever order the runs come in
    perm = rng.permutation(400)
    again = space_filling_subset(X[perm], y[perm], m)
    np.testing.assert_array_equal(X[perm][again], chosen)
    np.testing.assert_array_equal(y[perm][again], y[sub])
    # the first run is the one nearest the centre
    assert np.argmin(np.linalg.norm(X, axis=1)) == sub[0]
    np.testing.assert_array_equal(space_filling_subset(X, y, 400), np.arange(400))


def test_subset_hyperparameters_do_not_depend_on_the_runs_order():
    data = _data(60)
    a = surrogate.fit(data, ["a", "b"], "y", kind="gp", coding=CODING, restarts=1, hyperparameter_runs=20)
    b = surrogate.fit(data.iloc[::-1].reset_index(drop=True), ["a", "b"], "y", kind="gp", coding=CODING,
                      restarts=1, hyperparameter_runs=20)
    assert a.model.theta.tobytes() == b.model.theta.tobytes()


def test_the_maximum_kind_passes_the_bound_to_its_components():
    data = _data(60)
    data["y2"] = 52.0 + 0.5 * data["a"] - data["b"]
    data["top"] = np.maximum(data["y"], data["y2"])
    mx = surrogate.fit(data, ["a", "b"], "top", kind="maximum", components=["y", "y2"], coding=CODING,
                       component_options={"restarts": 0, "hyperparameter_runs": 25})
    assert [c.stats["hyperparameter_runs"] for c in mx.components] == [25, 25]


@pytest.mark.parametrize("bad", [-1, 1, 2.5, True, "all"])
def test_a_bad_bound_is_refused(bad):
    with pytest.raises(SurrogateError, match="hyperparameter_runs"):
        surrogate.fit(_data(10), ["a", "b"], "y", kind="gp", coding=CODING, hyperparameter_runs=bad)


def test_kept_hyperparameters_say_they_came_from_a_subset():
    """Refinement refits with the hyperparameters kept (refit_options(optimize=False)): the refitted
    GP's record still says on how many runs they were optimised."""
    data = _data(60)
    rs = surrogate.fit(data, ["a", "b"], "y", kind="gp", coding=CODING, restarts=0, hyperparameter_runs=20)
    opts = rs.refit_options(optimize=False)
    assert opts["theta_runs"] == 20 and opts["optimize"] is False
    more = _data(70, seed=6)
    kept = surrogate.fit(more, ["a", "b"], "y", kind="gp", coding=CODING, **opts)
    assert kept.stats["n"] == 70 and kept.stats["hyperparameter_runs"] == 20
    assert any("optimised on 20 space-filling runs of an earlier fit" in n for n in kept.stats["optimizer_notes"])
    np.testing.assert_array_equal(kept.model.theta, rs.model.theta)
    # a fit on every run passes nothing on, and keeps its record as it was
    plain = surrogate.fit(data.iloc[:30], ["a", "b"], "y", kind="gp", coding=CODING, restarts=0)
    assert "theta_runs" not in plain.refit_options(optimize=False)
    with pytest.raises(SurrogateError, match="theta_runs"):
        surrogate.fit(data, ["a", "b"], "y", kind="gp", coding=CODING, theta=list(rs.model.theta), theta_runs=20)


def test_a_large_gp_predicts_in_smaller_chunks_each_scikit_learns_to_the_last_bit():
    """Beyond 256 runs a chunk holds 2^18 kernel numbers; each chunk is scikit-learn's own predict of it."""
    from surrogate import gp as gp_module

    assert gp_module._chunk_rows(256) == gp_module._PREDICT_CHUNK == 2048
    assert gp_module._chunk_rows(300) == 2 ** 18 // 300 and gp_module._chunk_rows(10_000) == 64
    data = _data(300)
    rs = surrogate.fit(data, ["a", "b"], "y", kind="gp", coding=CODING, optimize=False,
                       theta=[np.log(2.0), np.log(0.7), np.log(1.3)])
    coded = np.random.default_rng(3).uniform(-1.0, 1.0, (2000, 2))
    step = gp_module._chunk_rows(300)
    parts = [rs.regressor.predict(coded[a:a + step], return_std=True) for a in range(0, len(coded), step)]
    mean, std = rs._mean_std([coded[:, 0], coded[:, 1]], True)
    assert np.array_equal(mean, np.concatenate([p[0] for p in parts]))
    assert np.array_equal(std, np.concatenate([p[1] for p in parts]))


@pytest.mark.parametrize("kind", ["gp", "maximum"])
def test_a_conservative_limit_is_the_first_crossing_of_scikit_learns_bound(kind):
    """The scan of a conservative limit skips the sd where the prediction alone exceeds the target;
    the limit is still the first crossing of mean + z sqrt(sd^2 + noise), with scikit-learn's mean and
    sd, found here by a dense scan and brentq (the maximum: Bonferroni level, largest component bound)."""
    from scipy.optimize import brentq
    from scipy.stats import norm

    data = _data(40)
    data["y2"] = 45.0 + 6.0 * data["a"] + 2.0 * data["b"]
    data["top"] = np.maximum(data["y"], data["y2"])
    theta = [np.log(2.0), np.log(0.7), np.log(1.3)]
    if kind == "gp":
        rs = surrogate.fit(data, ["a", "b"], "y", kind="gp", coding=CODING, theta=theta, optimize=False)
        parts, level = [rs], 0.95
    else:
        rs = surrogate.fit(data, ["a", "b"], "top", kind="maximum", components=["y", "y2"], coding=CODING,
                           component_options={"theta": theta, "optimize": False})
        parts, level = rs.components, 1.0 - 0.05 / 2
    target = 58.0

    def bound(a, b):
        x = np.column_stack([(np.atleast_1d(a) - 1.0), (np.full(np.size(a), b) - 1.0) / 2.0])
        out = []
        for p in parts:
            m, s = p.regressor.predict(x, return_std=True)
            out.append(m + norm.ppf(level) * np.sqrt(s ** 2 + p._noise_variance()))
        return np.max(out, axis=0)

    bs = np.array([-0.5, 0.5, 1.5, 2.5])
    got = rs.limit("a", target, confidence=0.95, b=bs)
    grid = np.linspace(0.0, 2.0, 4001)
    for b, value, status in zip(bs, np.atleast_1d(got.value), np.atleast_1d(got.status)):
        h = bound(grid, b) - target
        bad = np.flatnonzero(h > 0)
        if h[0] > 0:
            assert np.isnan(value)
        elif not len(bad):
            assert value == pytest.approx(2.0)
        else:
            j = bad[0]
            root = brentq(lambda a: bound(a, b)[0] - target, grid[j - 1], grid[j], xtol=1e-13)
            assert value == pytest.approx(root, abs=1e-9)
            # where the bound meets the target again at the range's end, the scan saw it too
            assert str(status) == ("high_feasible" if h[-1] <= 0 else "inside")


def test_the_subset_posterior_sd_bounds_scikit_learns_full_sd_from_above():
    """Conditioning a GP on more runs never raises its variance: the sd given the screening subset
    (scikit-learn's own regressor on those runs, same hyperparameters and nugget) is at least the sd
    given every run, at random points and at the training runs."""
    from surrogate import gp as gp_module
    from surrogate._gp_kernel import _SubsetStd

    data = _data(400)
    theta = [np.log(2.0), np.log(0.7), np.log(1.3)]
    rs = surrogate.fit(data, ["a", "b"], "y", kind="gp", coding=CODING, theta=theta, optimize=False)
    X, y = gp_coded(data), data["y"].to_numpy()
    rows = space_filling_subset(X, y, gp_module.SCREEN_RUNS)
    sub = _SubsetStd(rs.posterior, rows, rs.model.nugget)
    own = GaussianProcessRegressor(kernel=_kernel(theta), alpha=NUGGET, normalize_y=False, optimizer=None)
    # the subset's GP on the full fit's normalisation: scikit-learn's, fitted on the normalised runs
    scale, shift = float(np.ravel(rs.posterior.y_std)[0]), float(np.ravel(rs.posterior.y_mean)[0])
    own.fit(X[rows], (y[rows] - shift) / scale)
    pts = np.vstack([np.random.default_rng(7).uniform(-1.0, 1.0, (3000, 2)), X])
    np.testing.assert_allclose(sub(pts), own.predict(pts, return_std=True)[1] * scale, rtol=1e-7, atol=1e-9 * scale)
    full = rs.regressor.predict(pts, return_std=True)[1]
    assert np.all(sub(pts) >= full - 1e-9 * scale)
    assert np.mean(sub(pts) > 1.5 * full) > 0.2  # it is a real widening, not the same numbers


@pytest.mark.parametrize("kind", ["gp", "maximum"])
def test_screening_changes_no_conservative_limit_by_a_bit(kind, monkeypatch):
    """Over SCREEN_RUNS training runs a scan's bound is screened by the subset's sd; the limits,
    their statuses and the bounds at them are the same numbers as with every bound exact."""
    from surrogate import gp as gp_module

    data = _data(400)
    data["y2"] = 45.0 + 6.0 * data["a"] + 2.0 * data["b"]
    data["top"] = np.maximum(data["y"], data["y2"])
    theta = [np.log(2.0), np.log(0.7), np.log(1.3)]

    def limits():
        if kind == "gp":
            rs = surrogate.fit(data, ["a", "b"], "y", kind="gp", coding=CODING, theta=theta, optimize=False)
        else:
            rs = surrogate.fit(data, ["a", "b"], "top", kind="maximum", components=["y", "y2"], coding=CODING,
                               component_options={"theta": theta, "optimize": False})
        calls = []
        real = gp_module.GaussianProcessSurrogate._bound

        def counted(self, coded, level):
            calls.append(int(np.size(coded[0])))
            return real(self, coded, level)

        with monkeypatch.context() as m:
            m.setattr(gp_module.GaussianProcessSurrogate, "_bound", counted)
            bs = np.linspace(-1.0, 3.0, 41)
            out = [rs.limit("a", t, confidence=0.95, b=bs) for t in (52.0, 58.0, 64.0)]
        return out, sum(calls)

    screened, exact_rows_screened = limits()
    with monkeypatch.context() as m:  # every bound exact: no subset, no ceiling
        m.setattr(gp_module, "SCREEN_RUNS", 10 ** 9)
        m.setattr(gp_module.GaussianProcessSurrogate, "_mean_ceiling", lambda self: np.inf)
        exact, exact_rows = limits()
    for a, b in zip(screened, exact):
        assert np.asarray(a.value).tobytes() == np.asarray(b.value).tobytes()
        assert list(np.atleast_1d(a.status)) == list(np.atleast_1d(b.status))
        assert np.asarray(a.bound).tobytes() == np.asarray(b.bound).tobytes()
    assert exact_rows_screened < 0.5 * exact_rows  # the exact sd was needed for far fewer points
