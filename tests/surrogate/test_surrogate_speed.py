"""The quadratic's diagnostics without n refits: same numbers as statsmodels' refits.

No timings here (benchmarks/bench_fit.py prints them); these tests check that the
O(n p) deletion identity gives what the O(n² p²) leave-one-out refits give.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import statsmodels.api as sm
from scipy.stats import qmc
from statsmodels.stats.outliers_influence import OLSInfluence

import surrogate
from surrogate import _influence
from surrogate._polynomial import design_matrix, quadratic_exponents, to_coded
from surrogate_cases import HOBM_CODING, hobm_truth


def _lhs(n, seed=3):
    lo = np.array([v[0] for v in HOBM_CODING.values()])
    hi = np.array([v[1] for v in HOBM_CODING.values()])
    d = pd.DataFrame(qmc.scale(qmc.LatinHypercube(d=3, seed=seed).random(n), lo, hi), columns=list(HOBM_CODING))
    rng = np.random.default_rng(seed)
    d["y"] = hobm_truth(d.friction, d.mass, d.acceleration) + 3.0 * np.sin(d.acceleration * 3) \
        + rng.normal(0.0, 0.5, n)
    return d, lo, hi


def _explicit_loo(d, lo, hi):
    """Externally studentized residuals and PRESS from n explicit refits (the definition)."""
    X = design_matrix(to_coded(d[list(HOBM_CODING)].to_numpy(), lo, hi), quadratic_exponents(3))
    y = d["y"].to_numpy()
    full = sm.OLS(y, X).fit()
    h = OLSInfluence(full).hat_matrix_diag
    ext, press = np.empty(len(y)), 0.0
    for i in range(len(y)):
        keep = np.arange(len(y)) != i
        r = sm.OLS(y[keep], X[keep]).fit()
        ext[i] = full.resid[i] / np.sqrt(r.mse_resid) / np.sqrt(1 - h[i])
        press += float(y[i] - X[i] @ r.params) ** 2
    return ext, press


def test_deletion_identity_matches_refits_above_the_threshold():
    n = _influence.LOO_REFITS_MAX + 70
    d, lo, hi = _lhs(n)
    rs = surrogate.fit(d, list(HOBM_CODING), "y", coding=HOBM_CODING)
    ext, press = _explicit_loo(d, lo, hi)
    got = rs.influence["studentized_external"].to_numpy()
    np.testing.assert_allclose(got, ext, rtol=1e-10, atol=0)
    np.testing.assert_allclose(rs.stats["press"], press, rtol=1e-10)


def test_small_designs_keep_statsmodels_refits():
    d, lo, hi = _lhs(_influence.LOO_REFITS_MAX)
    rs = surrogate.fit(d, list(HOBM_CODING), "y", coding=HOBM_CODING)
    X = design_matrix(to_coded(d[list(HOBM_CODING)].to_numpy(), lo, hi), quadratic_exponents(3))
    ref = np.asarray(OLSInfluence(sm.OLS(d["y"].to_numpy(), X).fit()).resid_studentized_external)
    ext, _ = _explicit_loo(d, lo, hi)
    np.testing.assert_allclose(rs.influence["studentized_external"].to_numpy(), ext, rtol=1e-10)
    np.testing.assert_allclose(rs.influence["studentized_external"].to_numpy(), ref, rtol=1e-12)


def test_a_thousand_runs_give_the_standard_diagnostics():
    # Cook's distance from its definition: D_i = r_i² h_i / (p (1 - h_i)); leverages sum to p
    d, _, _ = _lhs(1000, seed=5)
    rs = surrogate.fit(d, list(HOBM_CODING), "y", coding=HOBM_CODING)
    inf, p = rs.influence, rs.stats["p"]
    np.testing.assert_allclose(inf.leverage.sum(), p, rtol=1e-12)
    np.testing.assert_allclose(inf.cooks_d, inf.studentized ** 2 * inf.leverage / (p * (1 - inf.leverage)),
                               rtol=1e-12)
    # external vs internal: t_i = r_i sqrt((n - p - 1) / (n - p - r_i²))
    n = len(d)
    r = inf.studentized.to_numpy()
    np.testing.assert_allclose(inf.studentized_external, r * np.sqrt((n - p - 1) / (n - p - r ** 2)),
                               rtol=1e-9)


def test_lack_of_fit_of_a_large_replicated_design_matches_the_indicator_regression():
    d, lo, hi = _lhs(120, seed=9)
    rep = d.iloc[:30].copy()
    rep["y"] += np.random.default_rng(1).normal(0.0, 0.5, 30)
    d = pd.concat([d, rep], ignore_index=True)
    rs = surrogate.fit(d, list(HOBM_CODING), "y", coding=HOBM_CODING)
    lof = rs.stats["lack_of_fit"]
    # pure error: within-setting sums of squares (pandas), the textbook definition
    ss_pe = float(d.groupby(list(HOBM_CODING))["y"].apply(lambda s: ((s - s.mean()) ** 2).sum()).sum())
    np.testing.assert_allclose(lof["ss_pure_error"], ss_pe, rtol=1e-10)
    assert lof["df_pure_error"] == 30 and lof["df_lack_of_fit"] == 120 - 10
    # F and p as statsmodels' compare_f_test of the quadratic in the cell-means regression
    X = design_matrix(to_coded(d[list(HOBM_CODING)].to_numpy(), lo, hi), quadratic_exponents(3))
    y = d["y"].to_numpy()
    _, groups = np.unique(X[:, 1:4].round(9), axis=0, return_inverse=True)
    cells = sm.OLS(y, np.eye(groups.max() + 1)[groups.ravel()]).fit()
    F, p, _ = cells.compare_f_test(sm.OLS(y, X).fit())
    np.testing.assert_allclose([lof["F"], lof["p_value"]], [F, p], rtol=1e-9)
