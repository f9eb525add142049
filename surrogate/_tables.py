"""The quadratic's tables: coefficients with their tests, lack of fit, the Type III ANOVA, the canonical analysis.

What the paper's kind reports about a least-squares fit, each computed from the
fitted statsmodels result and the coded design (scipy and statsmodels are
imported where a table needs them, as in :mod:`surrogate._fit`).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from surrogate._influence import cell_means
from surrogate._polynomial import design_matrix, to_natural

# Pure error this small relative to the total variation means the replicates agree
# to rounding: a deterministic simulation, where lack of fit cannot be tested.
_PURE_ERROR_RTOL = 1e-10


# Replicated settings are recognised on coded values rounded to this many digits.
_REPLICATE_DECIMALS = 9


# A quadratic part of B this close to singular has no unique stationary point.
_SINGULAR_RCOND = 1e-10


def _coef_table(beta, cov, df, alpha, names):
    from scipy import stats

    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        t = beta / se
    p = 2.0 * stats.t.sf(np.abs(t), df) if df > 0 else np.full_like(t, np.nan)
    q = stats.t.ppf(1.0 - alpha / 2.0, df) if df > 0 else np.nan
    return pd.DataFrame(
        {"coef": beta, "std_err": se, "t": t, "p_value": p,
         "ci_low": beta - q * se, "ci_high": beta + q * se},
        index=pd.Index(names, name="term"),
    )


def _lack_of_fit(res, coded, eta, D=None):
    """Classical lack-of-fit test against the cell-means (saturated) model.

    With blocks the saturated model is rsm's: the block effects plus one mean per
    distinct factor setting.
    """
    _, groups = np.unique(np.round(coded, _REPLICATE_DECIMALS), axis=0, return_inverse=True)
    groups = groups.ravel()
    m = int(groups.max()) + 1
    cells_X = None  # the n x m indicators are built only when needed (blocks, small designs)
    if D is not None:
        cells_X = np.hstack([np.eye(m)[groups], D])
        m = int(np.linalg.matrix_rank(cells_X))
    n = len(eta)
    df_pe = n - m
    df_lof = m - len(res.params)
    sst = float(np.sum((eta - eta.mean()) ** 2))
    base = {"n_distinct": m, "df_pure_error": df_pe, "df_lack_of_fit": df_lof}
    if df_pe == 0:
        return None, base, (
            "Lack of fit is not estimable: no setting was replicated, so there is no pure "
            "error; the fit is judged on held-out points (the validation section) instead."
        )
    cells = cell_means(eta, groups, m, cells_X)  # group means above 50 runs without blocks
    ss_pe = float(cells.ssr)
    if ss_pe <= _PURE_ERROR_RTOL * max(sst, np.finfo(float).tiny):
        return None, {**base, "ss_pure_error": ss_pe}, (
            "Lack of fit is not estimable: the replicated runs gave identical responses "
            "(a deterministic simulation), so the pure error is zero; the fit is judged on "
            "held-out points (the validation section) instead."
        )
    if df_lof <= 0:
        return None, {**base, "ss_pure_error": ss_pe}, (
            "Lack of fit is not estimable: the model has as many terms as there are distinct "
            "settings; the fit is judged on held-out points (the validation section) instead."
        )
    F, p, _ = cells.compare_f_test(res)
    ss_lof = float(res.ssr) - ss_pe
    lof = {
        "ss_lack_of_fit": ss_lof, "df_lack_of_fit": df_lof, "ms_lack_of_fit": ss_lof / df_lof,
        "ss_pure_error": ss_pe, "df_pure_error": df_pe, "ms_pure_error": ss_pe / df_pe,
        "F": float(F), "p_value": float(p),
    }
    verdict = "significant" if p < 0.05 else "not significant"
    return lof, base, (
        f"Lack of fit F = {F:.3f} on {df_lof} and {df_pe} df, p = {p:.4g}: {verdict} "
        "at the 5% level (pure error from replicated runs)."
    )


def _anova(res, exps, names, lof, blk=None, coded=None, eta=None):
    from statsmodels.stats.anova import anova_lm

    typ3 = anova_lm(res, typ=3)
    rows = []
    if blk is not None:
        # the block effects together, partial: the drop in fit without any of them
        from scipy import stats

        from statsmodels.regression.linear_model import OLS

        reduced = OLS(eta, design_matrix(coded, exps)).fit()
        ss = float(reduced.ssr) - float(res.ssr)
        dfb = float(blk.D.shape[1])
        F = (ss / dfb) / float(res.mse_resid)
        rows.append((blk.column, ss, dfb, ss / dfb, F, float(stats.f.sf(F, dfb, res.df_resid))))
    for j in range(1, len(exps)):
        r = typ3.loc[f"t{j}"]
        rows.append((names[j], r["sum_sq"], r["df"], r["sum_sq"] / r["df"], r["F"], r["PR(>F)"]))
    df_model = float(res.df_model)
    rows.insert(0, ("Model", float(res.ess), df_model, float(res.ess) / df_model if df_model else np.nan,
                    float(res.fvalue) if df_model else np.nan,
                    float(res.f_pvalue) if df_model else np.nan))
    rows.append(("Residual", float(res.ssr), float(res.df_resid), float(res.mse_resid), np.nan, np.nan))
    if lof is not None:
        rows.append(("Lack of fit", lof["ss_lack_of_fit"], float(lof["df_lack_of_fit"]),
                     lof["ms_lack_of_fit"], lof["F"], lof["p_value"]))
        rows.append(("Pure error", lof["ss_pure_error"], float(lof["df_pure_error"]),
                     lof["ms_pure_error"], np.nan, np.nan))
    rows.append(("Total", float(res.centered_tss), float(res.nobs - 1), np.nan, np.nan, np.nan))
    out = pd.DataFrame(rows, columns=["source", "sum_sq", "df", "mean_sq", "F", "p_value"])
    return out.set_index("source")


def canonical_analysis(beta, exps, factors, low, high):
    """Stationary point and eigen-analysis of ``eta = b0 + x'b + x'Bx`` (coded units).

    Returns
    -------
    dict
        ``stationary_coded`` / ``stationary_natural`` (factor -> value, NaN when B
        is singular), ``eigenvalues`` (descending, as rsm prints them),
        ``eigenvectors`` (rows = factors, column i pairs with eigenvalue i),
        ``kind`` ("maximum", "minimum", "saddle", or "ridge" when B is singular),
        ``inside`` (stationary point within the coded cube [-1, 1]^k), ``note``.
    """
    k = len(factors)
    bvec = np.zeros(k)
    B = np.zeros((k, k))
    for coef, row in zip(beta, exps):
        nz = np.flatnonzero(row)
        if row.sum() == 1:
            bvec[nz[0]] = coef
        elif row.sum() == 2 and len(nz) == 1:
            B[nz[0], nz[0]] = coef
        elif row.sum() == 2:
            B[nz[0], nz[1]] = B[nz[1], nz[0]] = coef / 2.0
    evals, evecs = np.linalg.eigh(B)
    order = np.argsort(evals)[::-1]
    evals, evecs = evals[order], evecs[:, order]
    scale = np.max(np.abs(evals)) if k else 0.0
    singular = scale == 0.0 or np.min(np.abs(evals)) <= _SINGULAR_RCOND * scale
    if singular:
        xs = np.full(k, np.nan)
        kind = "ridge"
        note = "B is singular: no unique stationary point (a ridge or a plane)."
    else:
        xs = np.linalg.solve(B, -0.5 * bvec)
        kind = "maximum" if np.all(evals < 0) else "minimum" if np.all(evals > 0) else "saddle"
        note = ""
    zs = to_natural(xs, low, high)
    return {
        "stationary_coded": {f: float(v) for f, v in zip(factors, xs)},
        "stationary_natural": {f: float(v) for f, v in zip(factors, zs)},
        "eigenvalues": [float(v) for v in evals],
        "eigenvectors": [[float(v) for v in r] for r in evecs],
        "kind": kind,
        "inside": bool(not singular and np.all(np.abs(xs) <= 1.0)),
        "note": note,
    }
