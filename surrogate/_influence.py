"""Externally studentized residuals without n refits (the deletion identity).

Deleting run ``i`` from a least-squares fit changes the residual sum of squares by
``e_i² / (1 - h_ii)`` (Belsley, Kuh & Welsch 1980, eq. 2.8; Cook & Weisberg 1982,
§2.2), so the leave-one-out residual variance is

    s²_(i) = (SSE - e_i² / (1 - h_ii)) / (n - p - 1)

and the externally studentized residual ``e_i / (s_(i) sqrt(1 - h_ii))``: O(n p)
from the fit's residuals and leverages instead of statsmodels' n refits, O(n² p²).
Small designs (at most :data:`LOO_REFITS_MAX` runs, every design the shipped studies
use) keep statsmodels' refits, so their files stay bit for bit as they were; the two
agree to about 1e-13 relative (``tests/surrogate/test_surrogate_speed.py``).
"""

from __future__ import annotations

import numpy as np

#: Up to this many runs the externally studentized residuals come from n refits
#: (statsmodels' ``OLSInfluence``); above, from the deletion identity.
LOO_REFITS_MAX = 50


def studentized_external(infl) -> np.ndarray:
    """Externally studentized residuals of a statsmodels ``OLSInfluence``.

    Parameters
    ----------
    infl : statsmodels.stats.outliers_influence.OLSInfluence

    Returns
    -------
    ndarray, shape (n_runs,)
        NaN where a run has leverage 1 or the deleted fit has no residual degrees of freedom.
    """
    if infl.nobs <= LOO_REFITS_MAX:
        return np.asarray(infl.resid_studentized_external)
    e = np.asarray(infl.resid, dtype=float)
    h = np.asarray(infl.hat_matrix_diag, dtype=float)
    res = infl.results
    df = float(res.df_resid) - 1.0
    with np.errstate(divide="ignore", invalid="ignore"):
        one_minus_h = 1.0 - h
        s2 = (float(res.ssr) - e * e / one_minus_h) / df if df > 0 else np.full_like(e, np.nan)
        # a deleted fit with (numerically) zero residual has s_(i) = 0, as the refit would
        s2 = np.maximum(s2, 0.0)
        return e / np.sqrt(s2) / np.sqrt(one_minus_h)


class CellMeans:
    """The cell-means (saturated) model of replicated settings, fitted by group means.

    What lack of fit needs of it, as statsmodels' OLS on the ``n x m`` indicator
    matrix gives it (``ssr``, ``df_resid``, ``compare_f_test``), in O(n) instead of
    the O(n m²) of that regression.
    """

    def __init__(self, eta: np.ndarray, groups: np.ndarray, m: int):
        eta = np.asarray(eta, dtype=float)
        means = np.bincount(groups, weights=eta, minlength=m) / np.bincount(groups, minlength=m)
        r = eta - means[groups]
        self.ssr = float(r @ r)
        self.df_resid = float(len(eta) - m)

    def compare_f_test(self, restricted):
        """F test of ``restricted`` (nested in the cell means), statsmodels' formula."""
        from scipy import stats

        df_diff = restricted.df_resid - self.df_resid
        f_value = (restricted.ssr - self.ssr) / df_diff / self.ssr * self.df_resid
        return f_value, stats.f.sf(f_value, df_diff, self.df_resid), df_diff


def cell_means(eta, groups, m: int, X=None):
    """The cell-means fit of lack of fit.

    ``X`` (the indicators beside block columns) is fitted by statsmodels' OLS; without
    it, small designs (at most :data:`LOO_REFITS_MAX` runs, so their files stay as they
    were) are fitted by OLS on the indicators and larger ones by :class:`CellMeans`.
    """
    if X is not None or len(eta) <= LOO_REFITS_MAX:
        from statsmodels.regression.linear_model import OLS

        return OLS(eta, np.eye(m)[groups] if X is None else X).fit()
    return CellMeans(eta, groups, m)
