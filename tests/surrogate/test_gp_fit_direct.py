"""The GP kind's fit options against the kriging formulas (Rasmussen & Williams 2006), fitted
in each test's body: kept hyperparameters, their bounds, the warm start, the nugget, the
log-marginal likelihood (R&W eq. 2.30) and the one-sided bound, worked out here with numpy
and scipy from the stored state, never from the code's own numbers.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy import stats

import surrogate
from surrogate.errors import SurrogateError
from surrogate_cases import GP_CODING, gp_coded, gp_data

CODING = GP_CODING
# the kernel's documented bounds in coded units (surrogate/_gp_kernel.py): signal variance of
# the normalised response 1e-3 .. 1e3, length scales 1e-2 .. 1e2
VAR_BOUNDS, ELL_BOUNDS = (1e-3, 1e3), (1e-2, 1e2)


def _data(n=14, seed=3):
    return gp_data(n, seed)


def _matern52(X1, X2, ell, variance):
    d = (X1[:, None, :] - X2[None, :, :]) / ell
    s = np.sqrt(5.0) * np.sqrt(np.sum(d * d, axis=-1))
    return variance * (1.0 + s + s * s / 3.0) * np.exp(-s)


def _kriging(data, theta, nugget, Xs):
    """Posterior mean and sd (R&W eq. 2.25-2.26) and the log-marginal likelihood (eq. 2.30) of the
    normalised response, in coded units, from log-hyperparameters ``theta``."""
    X, y = gp_coded(data), data["y"].to_numpy()
    mu, sd = y.mean(), y.std()
    z = (y - mu) / sd
    variance, ell = np.exp(theta[0]), np.exp(theta[1:])
    K = _matern52(X, X, ell, variance) + nugget * np.eye(len(X))
    alpha = np.linalg.solve(K, z)
    ks = _matern52(Xs, X, ell, variance)
    mean = mu + sd * ks @ alpha
    var = variance - np.sum(ks * np.linalg.solve(K, ks.T).T, axis=1)
    lml = -0.5 * z @ alpha - 0.5 * np.linalg.slogdet(K)[1] - 0.5 * len(z) * np.log(2.0 * np.pi)
    return mean, sd * np.sqrt(np.maximum(var, 0.0)), lml, sd


THETA = [np.log(2.0), np.log(0.7), np.log(1.3)]


def test_kept_hyperparameters_give_the_kriging_posterior_and_likelihood():
    data = _data()
    rs = surrogate.fit(data, ["a", "b"], "y", kind="gp", coding=CODING, theta=THETA, optimize=False,
                       nugget=1e-4, random_state=7)
    assert rs.model.theta == pytest.approx(THETA, rel=1e-15, abs=1e-15)
    assert rs.model.nugget == 1e-4 and rs.model.random_state == 7
    assert rs.model.restarts == 0  # nothing was optimised
    assert "hyperparameters kept as given (not optimised on these runs)" in rs.stats["optimizer_notes"]
    rng = np.random.default_rng(1)
    Xs = rng.uniform(-1.0, 1.0, (40, 2))
    mean, sd, lml, _ = _kriging(data, np.array(THETA), 1e-4, Xs)
    nat = {f: np.mean(CODING[f]) + 0.5 * np.ptp(CODING[f]) * Xs[:, i] for i, f in enumerate(("a", "b"))}
    assert rs.predict(**nat) == pytest.approx(mean, rel=1e-9)
    assert rs.predict_std(**nat) == pytest.approx(sd, rel=1e-6, abs=1e-9)
    assert rs.model.log_marginal_likelihood == pytest.approx(lml, rel=1e-9)
    assert rs.stats["log_marginal_likelihood"] == rs.model.log_marginal_likelihood


def test_hyperparameters_outside_the_kernels_bounds_are_clipped_into_them():
    data = _data()
    far = [50.0, -50.0, 50.0]
    rs = surrogate.fit(data, ["a", "b"], "y", kind="gp", coding=CODING, theta=far, optimize=False)
    want = np.log([VAR_BOUNDS[1], ELL_BOUNDS[0], ELL_BOUNDS[1]])
    assert rs.model.theta == pytest.approx(want, rel=1e-12)
    rs = surrogate.fit(data, ["a", "b"], "y", kind="gp", coding=CODING, theta=[-50.0, 50.0, -50.0],
                       optimize=False)
    assert rs.model.theta == pytest.approx(np.log([VAR_BOUNDS[0], ELL_BOUNDS[1], ELL_BOUNDS[0]]), rel=1e-12)


@pytest.mark.parametrize("theta", [[0.0, 0.0], [0.0, 0.0, 0.0, 0.0]])
def test_hyperparameters_of_the_wrong_length_are_refused(theta):
    with pytest.raises(SurrogateError, match=r"theta needs 3 values .*got %d" % len(theta)):
        surrogate.fit(_data(), ["a", "b"], "y", kind="gp", coding=CODING, theta=theta, optimize=False)


def test_a_fit_needs_two_runs():
    with pytest.raises(SurrogateError, match="1 complete runs cannot fit a Gaussian process; need at least 2"):
        surrogate.fit(_data(1), ["a", "b"], "y", kind="gp", coding=CODING)
    rs = surrogate.fit(_data(2), ["a", "b"], "y", kind="gp", coding=CODING, theta=THETA, optimize=False)
    assert rs.stats["n"] == 2


def test_a_warm_start_at_the_optimum_stays_at_the_optimum():
    data = _data()
    rs = surrogate.fit(data, ["a", "b"], "y", kind="gp", coding=CODING, restarts=2, random_state=0)
    assert rs.model.restarts == 2 and rs.model.random_state == 0
    opts = rs.refit_options()
    assert opts == {"theta": rs.model.theta.tolist(), "nugget": rs.model.nugget,
                    "random_state": rs.model.random_state, "restarts": 0}
    again = surrogate.fit(data, ["a", "b"], "y", kind="gp", coding=CODING, **opts)
    assert again.model.restarts == 0
    # a maximum of the likelihood is a fixed point of the optimiser started there
    assert again.model.log_marginal_likelihood >= rs.model.log_marginal_likelihood - 1e-6
    assert again.model.theta == pytest.approx(rs.model.theta, abs=1e-3)
    # the optimum found is one: it beats the kernel's default start and is the formula's value
    _, _, lml, _ = _kriging(data, rs.model.theta, rs.model.nugget, np.zeros((1, 2)))
    assert rs.model.log_marginal_likelihood == pytest.approx(lml, rel=1e-9)
    _, _, lml0, _ = _kriging(data, np.zeros(3), rs.model.nugget, np.zeros((1, 2)))
    assert rs.model.log_marginal_likelihood > lml0


def test_kept_refit_options_condition_the_same_gp_on_more_runs():
    data = _data()
    rs = surrogate.fit(data, ["a", "b"], "y", kind="gp", coding=CODING, theta=THETA, optimize=False,
                       nugget=1e-3, random_state=4)
    opts = rs.refit_options(optimize=False)
    assert opts == {"theta": pytest.approx(THETA), "nugget": 1e-3, "random_state": 4, "optimize": False}
    more = pd.concat([data, _data(6, seed=9)], ignore_index=True)
    grown = surrogate.fit(more, ["a", "b"], "y", kind="gp", coding=CODING, **opts)
    assert grown.model.theta == pytest.approx(THETA, rel=1e-15, abs=1e-15) and grown.model.nugget == 1e-3
    Xs = np.array([[0.1, -0.2], [0.9, 0.5]])
    mean, _, _, _ = _kriging(more, np.array(THETA), 1e-3, Xs)
    nat = {f: np.mean(CODING[f]) + 0.5 * np.ptp(CODING[f]) * Xs[:, i] for i, f in enumerate(("a", "b"))}
    assert grown.predict(**nat) == pytest.approx(mean, rel=1e-9)


@pytest.mark.parametrize("level", [0.9, 0.975])
def test_the_one_sided_bound_and_intervals_are_normal_quantiles_of_the_kriging_variance(level):
    data = _data()
    nugget = 0.02
    rs = surrogate.fit(data, ["a", "b"], "y", kind="gp", coding=CODING, theta=THETA, optimize=False,
                       nugget=nugget)
    Xs = np.array([[0.0, 0.0], [0.5, -0.7], [-0.9, 0.95]])
    mean, sd, _, s = _kriging(data, np.array(THETA), nugget, Xs)
    coded = [Xs[:, 0], Xs[:, 1]]
    new = np.sqrt(sd ** 2 + nugget * s ** 2)  # a new run's variance adds the nugget's, in response units
    assert rs._bound(coded, level) == pytest.approx(mean + stats.norm.ppf(level) * new, rel=1e-9)
    z = stats.norm.ppf(0.5 + 0.5 * level)
    lo, hi = rs._interval(coded, "prediction", level)
    assert lo == pytest.approx(mean - z * new, rel=1e-9) and hi == pytest.approx(mean + z * new, rel=1e-9)
    lo, hi = rs._interval(coded, "confidence", level)
    assert lo == pytest.approx(mean - z * sd, rel=1e-9) and hi == pytest.approx(mean + z * sd, rel=1e-9)
    assert rs._noise_variance() == pytest.approx(nugget * s ** 2, rel=1e-12)


def test_many_repeated_predictions_keep_only_the_last_few_and_hand_out_copies():
    data = _data()
    rs = surrogate.fit(data, ["a", "b"], "y", kind="gp", coding=CODING, theta=THETA, optimize=False)
    rng = np.random.default_rng(2)
    calls = [rng.uniform(-1.0, 1.0, (1024, 2)) for _ in range(6)]
    for X in calls:
        mean, sd, _, _ = _kriging(data, np.array(THETA), rs.model.nugget, X)
        for want_std in (False, True, True, False):
            m, s = rs._mean_std([X[:, 0], X[:, 1]], want_std)
            assert m == pytest.approx(mean, rel=1e-9)
            if want_std:
                assert s == pytest.approx(sd, rel=1e-6, abs=1e-9)
            else:
                assert s is None
            m[:] = 0.0  # the caller's copy
            if want_std:
                s[:] = -1.0
    assert len(rs._recent) == 4  # the last few large calls, no more
    # a call below the size kept is not kept
    small = rng.uniform(-1.0, 1.0, (1023, 2))
    rs._mean_std([small[:, 0], small[:, 1]], True)
    assert len(rs._recent) == 4
    # grid-shaped inputs come back in their shape
    ga, gb = np.meshgrid(np.linspace(-1, 1, 3), np.linspace(-1, 1, 4))
    m, s = rs._mean_std([ga, gb], True)
    mean, sd, _, _ = _kriging(data, np.array(THETA), rs.model.nugget, np.column_stack([ga.ravel(), gb.ravel()]))
    assert m.shape == s.shape == (4, 3)
    assert m.ravel() == pytest.approx(mean, rel=1e-9) and s.ravel() == pytest.approx(sd, rel=1e-6, abs=1e-9)


def test_a_file_without_the_normalisation_in_its_statistics_keeps_the_prediction_interval(tmp_path):
    """The schema lets a GP file leave ``statistics.y_std`` out; the regressor rebuilt from the
    runs normalises them itself, so a new run's variance is still sd² + nugget s², s the
    response's standard deviation."""
    import json

    data = _data()
    nugget = 0.05
    rs = surrogate.fit(data, ["a", "b"], "y", kind="gp", coding=CODING, theta=THETA, optimize=False,
                       nugget=nugget)
    path = tmp_path / "gp.json"
    rs.save(path)
    doc = json.loads(path.read_text())
    del doc["statistics"]["y_std"]
    path.write_text(json.dumps(doc))
    back = surrogate.load(path)
    assert "y_std" not in back.stats
    Xs = np.array([[0.2, 0.3], [-0.6, 0.8]])
    mean, sd, _, s = _kriging(data, np.array(THETA), nugget, Xs)
    assert s == pytest.approx(data["y"].std(ddof=0))
    z = stats.norm.ppf(0.95)
    lo, hi = back._interval([Xs[:, 0], Xs[:, 1]], "prediction", 0.9)
    assert hi - lo == pytest.approx(2.0 * z * np.sqrt(sd ** 2 + nugget * s ** 2), rel=1e-9)
    assert back._bound([Xs[:, 0], Xs[:, 1]], 0.95) == pytest.approx(mean + z * np.sqrt(sd ** 2 + nugget * s ** 2),
                                                                  rel=1e-9)


def test_the_documented_defaults_are_the_fits():
    # docs/surrogate.md: restarts=5, random_state=0, nugget=1e-8
    rs = surrogate.fit(_data(8), ["a", "b"], "y", kind="gp", coding=CODING)
    assert (rs.model.restarts, rs.model.random_state, rs.model.nugget) == (5, 0, 1e-8)


def test_keeping_hyperparameters_needs_them():
    with pytest.raises(SurrogateError, match="optimize = false needs theta"):
        surrogate.fit(_data(), ["a", "b"], "y", kind="gp", coding=CODING, optimize=False)


def test_numeric_text_for_theta_is_read_as_the_numbers_it_was_accepted_as():
    # the options check reads theta with float(); the fit must keep what was checked
    data = _data()
    text = surrogate.fit(data, ["a", "b"], "y", kind="gp", coding=CODING, optimize=False,
                         theta=[repr(float(t)) for t in THETA])
    assert text.model.theta == pytest.approx(THETA, rel=1e-15, abs=1e-15)


def test_the_largest_table_a_gp_takes_is_the_schemas_limit(monkeypatch):
    from surrogate import _schema

    monkeypatch.setattr(_schema, "MAX_GP_POINTS", 12)
    rs = surrogate.fit(_data(12), ["a", "b"], "y", kind="gp", coding=CODING, theta=THETA, optimize=False)
    assert rs.stats["n"] == 12  # at the limit: fitted
    with pytest.raises(SurrogateError) as err:
        surrogate.fit(_data(13), ["a", "b"], "y", kind="gp", coding=CODING, theta=THETA, optimize=False)
    assert str(err.value).startswith("the table: 13 training runs; a Gaussian process takes at most 12 ")


def _wavy(seed):
    """Runs whose likelihood has more than one optimum (a fast sine in a, noise): where the
    optimiser starts and how many random starts it gets decide which one a fit ends at."""
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1.0, 1.0, (14, 2))
    y = np.sin(6.0 * X[:, 0]) + 0.3 * X[:, 1] + 0.3 * rng.standard_normal(14)
    return pd.DataFrame({"a": 1.0 + X[:, 0], "b": 1.0 + 2.0 * X[:, 1], "y": y})


def _sklearn(rs, start=None, restarts=0, random_state=0):
    """scikit-learn's own fit of the documented kernel and options on the surrogate's stored runs."""
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import ConstantKernel, Matern

    kernel = ConstantKernel(1.0, VAR_BOUNDS) * Matern(length_scale=np.ones(2), length_scale_bounds=ELL_BOUNDS,
                                                      nu=2.5)
    if start is not None:
        kernel = kernel.clone_with_theta(np.asarray(start, float))
    g = GaussianProcessRegressor(kernel=kernel, alpha=rs.model.nugget, normalize_y=True,
                                 n_restarts_optimizer=restarts, random_state=random_state)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return g.fit(rs.model.X, rs.model.y)


def test_a_warm_start_starts_the_optimiser_there():
    data = _wavy(0)
    start = np.log([0.01, 50.0, 50.0])
    warm = surrogate.fit(data, ["a", "b"], "y", kind="gp", coding=CODING, theta=start.tolist(), restarts=0)
    cold = surrogate.fit(data, ["a", "b"], "y", kind="gp", coding=CODING, restarts=0)
    ref = _sklearn(warm, start)
    assert warm.model.theta == pytest.approx(ref.kernel_.theta, rel=1e-12, abs=1e-12)
    assert warm.model.log_marginal_likelihood == pytest.approx(ref.log_marginal_likelihood_value_, rel=1e-12)
    # the premise: from the default start the optimiser ends at another optimum
    assert cold.model.log_marginal_likelihood > warm.model.log_marginal_likelihood + 0.5


def test_the_restarts_are_scikit_learns_with_the_same_seed():
    data = _wavy(1)
    rs = surrogate.fit(data, ["a", "b"], "y", kind="gp", coding=CODING, restarts=3, random_state=1)
    ref = _sklearn(rs, restarts=3, random_state=1)
    assert np.array_equal(rs.model.theta, ref.kernel_.theta)
    assert rs.model.log_marginal_likelihood == ref.log_marginal_likelihood_value_
    again = surrogate.fit(data, ["a", "b"], "y", kind="gp", coding=CODING, restarts=3, random_state=1)
    assert np.array_equal(again.model.theta, rs.model.theta)  # deterministic
    # the premise: the default start alone ends elsewhere, so the restarts decide the answer
    alone = _sklearn(rs, restarts=0)
    assert np.max(np.abs(alone.kernel_.theta - rs.model.theta)) > 0.1


def test_an_irrelevant_factor_runs_into_its_bound_and_the_optimisers_warning_is_a_note():
    # y ignores b: its length scale grows to the kernel's upper bound, which scikit-learn warns of
    rng = np.random.default_rng(6)
    a, b = rng.uniform(*CODING["a"], 14), rng.uniform(*CODING["b"], 14)
    data = pd.DataFrame({"a": a, "b": b, "y": np.sin(2.0 * a)})
    rs = surrogate.fit(data, ["a", "b"], "y", kind="gp", coding=CODING, restarts=0)
    assert rs.model.theta[2] == pytest.approx(np.log(ELL_BOUNDS[1]))
    notes = rs.stats["optimizer_notes"]
    assert any(n.startswith("The optimal value found for dimension 1 of parameter k2__length_scale is close "
                            "to the specified upper bound") for n in notes), notes


def test_a_warning_of_several_lines_is_noted_by_its_first(monkeypatch):
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.gaussian_process import GaussianProcessRegressor
    import warnings

    original = GaussianProcessRegressor._constrained_optimization

    def warn_then_optimise(self, *args, **kwargs):
        warnings.warn("lbfgs failed to converge (status=2):\nABNORMAL_TERMINATION_IN_LNSRCH.", ConvergenceWarning)
        return original(self, *args, **kwargs)

    monkeypatch.setattr(GaussianProcessRegressor, "_constrained_optimization", warn_then_optimise)
    rs = surrogate.fit(_data(), ["a", "b"], "y", kind="gp", coding=CODING, restarts=0)
    assert "lbfgs failed to converge (status=2):" in rs.stats["optimizer_notes"]
    assert not any("ABNORMAL" in n for n in rs.stats["optimizer_notes"])


def test_the_fit_records_its_study_and_scikit_learns_version():
    import sklearn

    rs = surrogate.fit(_data(), ["a", "b"], "y", kind="gp", coding=CODING, theta=THETA, optimize=False,
                       study_hash="0123abcd")
    assert rs.study_hash == "0123abcd"
    assert rs.created["scikit-learn"] == sklearn.__version__


class _Counting:
    """A posterior that counts the rows it is asked to evaluate (and whether with the std)."""

    def __init__(self, post):
        self.post, self.calls = post, []

    def __call__(self, X, want_std):
        self.calls.append((len(X), bool(want_std)))
        return self.post(X, want_std)


def test_the_last_four_large_predictions_are_kept_and_a_fifth_pushes_out_the_oldest():
    """The documented cache of ``_mean_std``: a call of at least 1024 rows is kept with what it
    computed; the same rows again are answered from it (a mean from a mean-and-std call too, a
    std only if it was computed), in their shape, and the least recently used of five is dropped."""
    data = _data()
    rs = surrogate.fit(data, ["a", "b"], "y", kind="gp", coding=CODING, theta=THETA, optimize=False)
    post = _Counting(rs.posterior)
    rs._posterior = post
    rng = np.random.default_rng(12)
    X1, Xm, X2, X3, X4 = (rng.uniform(-1.0, 1.0, (1024, 2)) for _ in range(5))

    def ask(X, want_std):
        return rs._mean_std([X[:, 0], X[:, 1]], want_std)

    def n():
        return len(post.calls)

    mean1, sd1, _, _ = _kriging(data, np.array(THETA), rs.model.nugget, X1)
    ask(X1, True)
    assert n() == 1
    m, s = ask(X1, False)  # the mean of the kept mean-and-std call
    assert n() == 1 and s is None and m == pytest.approx(mean1, rel=1e-9)
    m, s = ask(X1, True)
    assert n() == 1 and s == pytest.approx(sd1, rel=1e-6, abs=1e-9)
    ask(Xm, False)
    assert post.calls[-1] == (1024, False)
    ask(Xm, True)  # a kept mean has no std: computed now, and kept with it
    assert n() == 3 and post.calls[-1] == (1024, True)
    ask(Xm, True), ask(Xm, False)
    assert n() == 3
    for X in (X2, X3, X4):
        ask(X, True)
    assert n() == 6
    # five kept calls are one too many: X1 was used least recently and is evaluated again
    ask(X1, False)
    assert n() == 7
    for X in (X4, X3, X2):  # the three newest stayed
        ask(X, True)
    assert n() == 7
    ask(Xm, True)  # pushed out by X1
    assert n() == 8
    # a grid of 32 x 32 points is kept too and handed back in its shape
    ga, gb = np.meshgrid(np.linspace(-1, 1, 32), np.linspace(-1, 1, 32))
    first = rs._mean_std([ga, gb], True)
    again = rs._mean_std([ga, gb], True)
    assert n() == 9 and again[0].shape == again[1].shape == (32, 32)
    assert np.array_equal(again[0], first[0]) and np.array_equal(again[1], first[1])
    assert rs._mean_std([ga, gb], False)[0].shape == (32, 32)


def test_fit_gp_called_directly_checks_its_options_too():
    # surrogate.fit checks the options before; fit_gp is public and takes training data as well
    from surrogate._data import training_data
    from surrogate.gp import fit_gp

    td = training_data(_data(), ["a", "b"], "y", coding=CODING)
    with pytest.raises(SurrogateError, match="optimize = false needs theta"):
        fit_gp(td, optimize=False)
    rs = fit_gp(td, theta=THETA, optimize=False)
    assert rs.model.theta == pytest.approx(THETA, rel=1e-15, abs=1e-15)
