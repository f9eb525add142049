"""rsm's sequential analysis of variance: Block, FO, TWI, PQ, then residual, lack of fit, pure error.

The Type III table of :attr:`ResponseSurface.anova` tests each term given all
the others (Design-Expert's style). The sequential table here adds the model's
groups of terms in order - the block effects (when fitted), the first-order
terms (FO), the two-factor interactions (TWI), the pure quadratics (PQ) - and
each row's sum of squares is the drop in the residual sum of squares when that
group joins the groups before it (R's ``anova(rsm(...))``, type I). Each
group's F is its mean square over the residual mean square of the full model.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from surrogate._polynomial import design_matrix
from surrogate.quantiles import f_sf

#: Group labels of the sequential table, in the order they enter the model.
GROUPS = (("FO", "first-order terms"), ("TWI", "two-factor interactions"), ("PQ", "pure quadratic terms"))


def term_group(row) -> str | None:
    """``"FO"``, ``"TWI"`` or ``"PQ"`` for a term's exponent row (None: the intercept)."""
    row = np.asarray(row)
    if row.sum() == 0:
        return None
    if row.sum() == 1:
        return "FO"
    return "PQ" if row.max() >= 2 else "TWI"


def _ssr(X, y) -> float:
    beta, *_ = np.linalg.lstsq(X, y, rcond=None)
    r = y - X @ beta
    return float(r @ r)


def sequential_table(coded, eta, exps, factors, D=None, block=None, lof=None) -> pd.DataFrame:
    """The sequential ANOVA (see the module docstring).

    Parameters
    ----------
    coded : ndarray, shape (n, k)
    eta : ndarray, shape (n,)
        Response on the model scale.
    exps : ndarray of int, shape (n_terms, k)
        The fitted polynomial terms (intercept first).
    factors : list of str
    D : ndarray, shape (n, n_blocks - 1), optional
        Block indicator columns; ``block`` the block column's name.
    lof : dict, optional
        The fit's lack-of-fit record (``stats["lack_of_fit"]``).

    Returns
    -------
    DataFrame
        Indexed by ``source`` (``"Block"``, ``"FO(a, b)"``, ``"TWI(a, b)"``,
        ``"PQ(a, b)"``, ``"Residual"``, ``"Lack of fit"``, ``"Pure error"``):
        sum_sq, df, mean_sq, F, p_value.
    """
    eta = np.asarray(eta, dtype=float)
    X = design_matrix(coded, exps)
    groups = [term_group(r) for r in exps]
    cols = [X[:, [0]]]
    rows = []
    prev = _ssr(cols[0], eta)
    steps = []
    if D is not None:
        steps.append((block or "Block", D))
    label = ", ".join(factors)
    for g, _ in GROUPS:
        idx = [j for j, gj in enumerate(groups) if gj == g]
        if idx:
            steps.append((f"{g}({label})", X[:, idx]))
    for name, M in steps:
        cols.append(M)
        ssr = _ssr(np.hstack(cols), eta)
        rows.append([name, prev - ssr, float(M.shape[1])])
        prev = ssr
    n = len(eta)
    p = sum(c.shape[1] for c in cols)
    df_res = n - p
    ms_res = prev / df_res if df_res > 0 else np.nan
    out = []
    for name, ss, df in rows:
        ms = ss / df
        F = ms / ms_res if df_res > 0 else np.nan
        out.append((name, ss, df, ms, F, float(f_sf(F, df, df_res)) if df_res > 0 else np.nan))
    out.append(("Residual", prev, float(df_res), ms_res, np.nan, np.nan))
    if lof is not None:
        out.append(("Lack of fit", lof["ss_lack_of_fit"], float(lof["df_lack_of_fit"]),
                    lof["ms_lack_of_fit"], lof["F"], lof["p_value"]))
        out.append(("Pure error", lof["ss_pure_error"], float(lof["df_pure_error"]),
                    lof["ms_pure_error"], np.nan, np.nan))
    table = pd.DataFrame(out, columns=["source", "sum_sq", "df", "mean_sq", "F", "p_value"])
    return table.set_index("source")


__all__ = ["sequential_table", "term_group", "GROUPS"]
