"""Least-squares fit of the second-order model with statsmodels, and its statistics.

The fitting half of the ``"quadratic"`` kind (:class:`surrogate.surface.ResponseSurface`);
:func:`surrogate.fit` hands it a checked :class:`~surrogate._data.TrainingData`.
"""

from __future__ import annotations

# statsmodels and scipy are imported where a fit needs them, not with the module: loading a
# surrogate file and answering a limit (``doe limit``) needs neither (about 1 s of imports).
# statsmodels' submodules, not ``statsmodels.api`` (its graphics and datasets: 0.4 s more).

from dataclasses import dataclass

import numpy as np
import pandas as pd

from surrogate._data import TrainingData
from surrogate._influence import cell_means, studentized_external
from surrogate.anova import sequential_table
from surrogate.blocks import block_map, block_term, block_weights
from surrogate.base import KindSpec, Question, created_stamp
from surrogate.errors import SurrogateError
from surrogate._polynomial import (
    INTERCEPT,
    MODEL_ORDERS,
    contains,
    model_exponents,
    design_matrix,
    natural_transform,
    quadratic_exponents,
    term_names,
    to_natural,
)
from surrogate.surface import QuadraticFit, ResponseSurface

# Pure error this small relative to the total variation means the replicates agree
# to rounding: a deterministic simulation, where lack of fit cannot be tested.
_PURE_ERROR_RTOL = 1e-10
# Replicated settings are recognised on coded values rounded to this many digits.
_REPLICATE_DECIMALS = 9
# A quadratic part of B this close to singular has no unique stationary point.
_SINGULAR_RCOND = 1e-10
_BOXCOX_BOUNDS = (-3.0, 3.0)

#: Options of the quadratic kind: name -> (default, description).
OPTIONS = {
    "transform": (None, "response transform: None, 'log' or 'boxcox'"),
    "reduce": (False, "hierarchical backward elimination of terms with p > alpha"),
    "alpha": (0.05, "significance level of reduce and of the coefficients' intervals"),
    "model": ("quadratic", "model order: 'quadratic' (SO), 'first-order' (FO) or 'interaction' (FO + TWI)"),
    "block": (None, "column of block labels: a categorical fixed effect (no squares or interactions)"),
    "collapse_replicates": (False, "True: identical runs (same factor values, block and response) count "
                                   "once, for a deterministic simulation; False: every run counts, as R rsm"),
}


def check_options(transform=None, reduce=False, alpha=0.05, model="quadratic", block=None,
                  collapse_replicates=False) -> None:
    if not isinstance(collapse_replicates, bool):
        raise SurrogateError(f"collapse_replicates must be True or False, got {collapse_replicates!r}")
    if model not in MODEL_ORDERS:
        raise SurrogateError(f"model must be one of {', '.join(repr(m) for m in MODEL_ORDERS)}, got {model!r}")
    if transform not in (None, "log", "boxcox"):
        raise SurrogateError(f"transform must be None, 'log' or 'boxcox', got {transform!r}")
    if not isinstance(alpha, (int, float)) or not 0.0 < alpha < 1.0:
        raise SurrogateError(f"alpha must be a number in (0, 1), got {alpha!r}")


@dataclass(frozen=True)
class _Terms:
    """What the OLS step decided: the kept terms, the transform and the removals."""

    exps: np.ndarray
    names: list
    transform: str | None
    lam: float | None
    removed: list
    alpha: float
    reduce: bool
    eta: np.ndarray


def fit_quadratic(td: TrainingData, *, transform: str | None = None, reduce: bool = False,
                  alpha: float = 0.05, model: str = "quadratic", collapse_replicates: bool = False,
                  study_hash: str | None = None, question: Question | None = None) -> ResponseSurface:
    """Fit a full second-order (quadratic) response surface by ordinary least squares.

    See :func:`surrogate.fit` (kind ``"quadratic"``) for the options. For
    ``transform="boxcox"`` lambda maximises the Box-Cox profile log-likelihood of
    this regression (scipy); ``reduce`` drops, one at a time, the least significant
    term with p > ``alpha`` that no remaining term contains.
    """
    check_options(transform, reduce, alpha, model)
    collapsed = None
    if collapse_replicates:
        td, collapsed = collapse_identical_runs(td)
    factors, y = list(td.factors), td.y
    exps = quadratic_exponents(len(factors)) if model == "quadratic" else model_exponents(len(factors), model)
    blk = _blocks(td)
    n_terms = len(exps) + (0 if blk is None else blk.D.shape[1])
    if len(y) <= n_terms:
        what = "quadratic" if model == "quadratic" else f"{model} model"
        extra = "" if blk is None else f" (with {blk.D.shape[1]} block effects)"
        raise SurrogateError(
            f"{len(y)} complete runs cannot fit a {len(factors)}-factor {what} "
            f"with {n_terms} terms{extra}; need more than {n_terms}"
        )
    coded = td.coded
    lam = None
    if transform is not None:
        if np.any(y <= 0):
            raise SurrogateError(
                f"a {transform} transform needs a positive response; min {td.response} = {y.min():g}"
            )
        if transform == "log":
            eta = np.log(y)
        else:
            X0 = design_matrix(coded, exps)
            lam = _boxcox_lambda(y, X0 if blk is None else np.hstack([X0, blk.D]))
            from scipy import special

            eta = special.boxcox(y, lam)
    else:
        eta = y

    D = None if blk is None else blk.D
    res, exps, removed = _fit_ols(coded, eta, exps, reduce, alpha, factors, D)
    terms = _Terms(exps, term_names(exps, factors), transform, lam, removed, alpha, reduce, eta)
    surface = _build(res, terms, td, study_hash, question, model, blk)
    if collapsed:
        # only when something was collapsed: other files keep their layout
        surface.stats["collapsed_replicates"] = collapsed
        if surface.stats["lack_of_fit"] is None and surface.stats["replicates"]["df_pure_error"] == 0:
            surface.stats["residual_variance_is"] = (
                "the lack-of-fit mean square: identical deterministic runs were counted once, so "
                "there is no pure error and the residual is all lack of fit")
    return surface


def collapse_identical_runs(td: TrainingData):
    """Count identical runs once: the same factor values (and block) and an identical response.

    A deterministic simulation repeats itself exactly, so a repeated run adds no
    information; counted twice it doubles the point's weight and gives s² a
    spurious pure-error degree of freedom. Runs that repeat a setting but differ
    in the response (real replicates) are all kept. Returns the reduced table and
    ``{"kept": run labels, "dropped": {dropped label: kept label}}`` (None when
    nothing repeats).
    """
    key = np.round(td.coded, _REPLICATE_DECIMALS)
    seen: dict = {}
    keep = np.ones(len(td.y), dtype=bool)
    dropped = {}
    for i in range(len(td.y)):
        k = (tuple(key[i]), None if td.blocks is None else td.blocks[i], float(td.y[i]))
        if k in seen:
            keep[i] = False
            dropped[_label(td.index[i])] = _label(td.index[seen[k]])
        else:
            seen[k] = i
    if keep.all():
        return td, None
    from dataclasses import replace

    out = replace(td, Z=td.Z[keep], coded=td.coded[keep], y=td.y[keep], index=td.index[keep],
                  blocks=None if td.blocks is None else td.blocks[keep])
    return out, {"rule": "same factor values, block and response: one run", "dropped": dropped}


def _label(v):
    return v.item() if isinstance(v, np.generic) else v


@dataclass(frozen=True)
class _BlockDesign:
    """Treatment coding of the block labels: the first (sorted) level is the reference."""

    column: str
    levels: list
    D: np.ndarray  # (n, n_levels - 1) indicator columns of the non-reference levels
    labels: np.ndarray


def _blocks(td: TrainingData):
    if td.block is None:
        return None
    labels = np.asarray(td.blocks, dtype=str)
    levels = sorted(set(labels.tolist()))
    if len(levels) < 2:
        raise SurrogateError(f"block column {td.block!r} has a single level {levels!r}; "
                             "a block effect needs at least two blocks")
    D = np.column_stack([(labels == lv).astype(float) for lv in levels[1:]])
    return _BlockDesign(td.block, levels, D, labels)


# ------------------------------------------------------------------- fitting
def _frame(coded, eta, exps, D=None):
    # statsmodels' formulas see only generated names (y, t1, t2, ...): the user's
    # factor names never reach patsy, so keywords and spaces are harmless.
    X = design_matrix(coded, exps)
    cols = {f"t{j}": X[:, j] for j in range(1, X.shape[1])}
    if D is not None:
        # block indicators after the polynomial terms: params[:len(exps)] stay the terms
        cols.update({f"b{j}": D[:, j] for j in range(D.shape[1])})
        X = np.hstack([X, D])
    frame = pd.DataFrame(cols)
    frame["y"] = eta
    formula = "y ~ " + (" + ".join(cols) if cols else "1")
    return frame, formula, X


def _ols(coded, eta, exps, D=None, factors=None):
    frame, formula, X = _frame(coded, eta, exps, D)
    rank = np.linalg.matrix_rank(X)
    if rank < X.shape[1]:
        raise SurrogateError(
            f"the design cannot estimate all {X.shape[1]} terms of the model (rank {rank}): "
            + _rank_cause(X, exps, factors, D, np.asarray(coded, dtype=float))
        )
    from statsmodels.formula.api import ols

    return ols(formula, data=frame).fit()


def _rank_cause(X, exps, factors, D, coded):
    """Name the first term whose column is all zero or a combination of the earlier ones."""
    names = term_names(exps, factors or [f"x{i + 1}" for i in range(exps.shape[1])])
    names = names + [f"block effect {j + 1}" for j in range(0 if D is None else D.shape[1])]
    for j in range(X.shape[1]):
        if np.all(np.abs(X[:, j]) < 1e-12):
            return (f"the column of {names[j]} is zero at every run, so its coefficient "
                    "cannot be estimated (choose a smaller model or add runs)")
        if np.linalg.matrix_rank(X[:, :j + 1]) < j + 1:
            row = exps[j] if j < len(exps) else None
            if row is not None and row.max() == 2 and row.sum() == 2:
                i = int(np.argmax(row))
                levels = len(np.unique(np.round(coded[:, i], _REPLICATE_DECIMALS)))
                if levels < 3:
                    return (f"{names[j]} needs at least three levels of its factor, and the "
                            f"design has {levels} (choose a smaller model or add runs)")
            _, _, vt = np.linalg.svd(X[:, :j + 1])
            null = vt[-1]
            partners = [names[i] for i in np.flatnonzero(np.abs(null[:j]) > 1e-8 * np.abs(null).max())]
            return (f"the column of {names[j]} is aliased with {', '.join(partners) or 'earlier terms'} "
                    "(a linear combination of them at these runs; choose a smaller model or add runs)")
    return "the model matrix is rank deficient"  # pragma: no cover - rank said so


def _fit_ols(coded, eta, exps, reduce, alpha, factors, D=None):
    res = _ols(coded, eta, exps, D, factors)
    removed = []
    while reduce:
        p = np.asarray(res.pvalues)
        candidates = [
            j for j in range(1, len(exps))
            if not any(contains(exps[i], exps[j]) for i in range(len(exps)) if i != j)
        ]
        if not candidates:
            break
        j = max(candidates, key=lambda j: p[j])
        if not p[j] > alpha:
            break
        removed.append({"term": term_names(exps[j:j + 1], factors)[0], "p_value": float(p[j])})
        exps = np.delete(exps, j, axis=0)
        res = _ols(coded, eta, exps, D, factors)
    return res, exps, removed


def _profile_loglik(lam, y, X):
    # Box & Cox (1964): profile log-likelihood of lambda for the regression,
    # -n/2 log(SSE/n) + (lambda - 1) sum(log y).
    from scipy import special
    from statsmodels.regression.linear_model import OLS

    z = special.boxcox(y, lam)
    sse = float(np.sum(OLS(z, X).fit().resid ** 2))
    return -0.5 * len(y) * np.log(sse / len(y)) + (lam - 1.0) * np.sum(np.log(y))


def _boxcox_lambda(y, X):
    from scipy import optimize

    opt = optimize.minimize_scalar(
        lambda lam: -_profile_loglik(lam, y, X), bounds=_BOXCOX_BOUNDS, method="bounded",
        options={"xatol": 1e-6},
    )
    return float(opt.x)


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


def _block_record(blk: _BlockDesign, beta_full, cov_full, n_terms):
    """The stored block state: levels, effects (reference 0) and the full coefficients."""
    effects = [0.0] + [float(v) for v in beta_full[n_terms:]]
    return {
        "column": blk.column, "levels": list(blk.levels), "reference": blk.levels[0],
        "effects": dict(zip(blk.levels, effects)),
        "runs": {lv: int(np.sum(blk.labels == lv)) for lv in blk.levels},
        "at": None,
        "params_full": [float(v) for v in beta_full],
        "covariance_full": [[float(v) for v in r] for r in cov_full],
    }


def _build(res, terms: _Terms, td: TrainingData, study_hash, question, order="quadratic",
           blk=None) -> ResponseSurface:
    exps, names, alpha = terms.exps, terms.names, terms.alpha
    factors, coded, eta, transform = list(td.factors), td.coded, terms.eta, terms.transform
    beta = np.asarray(res.params, dtype=float)
    cov = np.asarray(res.cov_params(), dtype=float)
    blocks = None
    if blk is not None:
        # the surface predicts averaged over the blocks (equal weights); at_block() picks one
        nb = blk.D.shape[1]
        beta_full, cov_full = beta, cov
        blocks = _block_record(blk, beta_full, cov_full, len(exps))
        L = block_map(len(exps), nb, block_weights(blk.levels))
        beta, cov = L @ beta_full, L @ cov_full @ L.T
    df = int(round(res.df_resid))
    low = np.array([td.coding[f][0] for f in factors])
    high = np.array([td.coding[f][1] for f in factors])
    try:
        T = natural_transform(exps, low, high)
    except ValueError:  # pragma: no cover - reduction keeps the model hierarchical
        raise SurrogateError("the reduced model is not hierarchical; natural coefficients are undefined") from None
    lof, lof_base, lof_note = _lack_of_fit(res, coded, eta, None if blk is None else blk.D)

    import warnings

    from statsmodels.stats.outliers_influence import OLSInfluence
    from statsmodels.tools.sm_exceptions import SingularMatrixWarning

    # a run of leverage 1 (the only one at its level) leaves a singular design when deleted:
    # statsmodels warns from inside its leave-one-out refit, with a line of its own source, on
    # the user's terminal; the run's leverage (1) and the PRESS statistic (NaN then) say it
    with np.errstate(divide="ignore", invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", SingularMatrixWarning)
        infl = OLSInfluence(res)
        lev = np.asarray(infl.hat_matrix_diag)
        cooks = np.asarray(infl.cooks_distance[0])
        stud = np.asarray(infl.resid_studentized_internal)
        stud_ext = studentized_external(infl)  # deletion identity, no n refits
        press = float(infl.ess_press) if np.all(lev < 1.0 - 1e-10) else float("nan")
    sst = float(res.centered_tss)
    rmse = float(np.sqrt(res.mse_resid)) if df > 0 else float("nan")
    mean = float(np.mean(eta))
    stats_ = {
        "n": int(res.nobs),
        "n_dropped": td.n_dropped,
        "p": int(len(res.params)),
        "df_resid": df,
        "r2": float(res.rsquared),
        "adj_r2": float(res.rsquared_adj),
        "pred_r2": 1.0 - press / sst if np.isfinite(press) and sst > 0 else float("nan"),
        "press": press,
        "rmse": rmse,
        "mean": mean,
        "cv_percent": 100.0 * rmse / abs(mean) if mean != 0 else float("nan"),
        "f_value": float(res.fvalue) if res.df_model else float("nan"),
        "f_pvalue": float(res.f_pvalue) if res.df_model else float("nan"),
        "lack_of_fit": lof,
        "lack_of_fit_note": lof_note,
        "replicates": lof_base,
        "scale": "transformed" if transform else "response",
        "alpha": float(alpha),
    }
    fitted = np.asarray(res.fittedvalues)
    canonical = canonical_analysis(beta, exps, factors, low, high)
    if blk is None:
        coefficients = _coef_table(beta, cov, df, alpha, names)
        natural = _coef_table(T @ beta, T @ cov @ T.T, df, alpha, names)
    else:
        # rsm's table: the intercept is the reference block's, then the block effects
        n, nb = len(exps), blk.D.shape[1]
        order_ = [0] + list(range(n, n + nb)) + list(range(1, n))
        full_names = names + [block_term(blk.column, lv) for lv in blk.levels[1:]]
        Tf = np.eye(n + nb)
        Tf[:n, :n] = T
        P = np.eye(n + nb)[order_]
        shown = [full_names[i] for i in order_]
        coefficients = _coef_table(P @ beta_full, P @ cov_full @ P.T, df, alpha, shown)
        natural = _coef_table(P @ Tf @ beta_full, P @ Tf @ cov_full @ Tf.T @ P.T, df, alpha, shown)
    model = QuadraticFit(
        exponents=exps, params=beta, cov_params=cov, scale=float(res.scale), df_resid=df,
        transform=transform, boxcox_lambda=terms.lam,
        coefficients=coefficients, natural_coefficients=natural,
        anova=_anova(res, exps, names, lof, blk, coded, eta), stats=stats_,
        influence=pd.DataFrame(
            {"observed": eta, "fitted": fitted, "residual": eta - fitted, "leverage": lev,
             "cooks_d": cooks, "studentized": stud, "studentized_external": stud_ext},
            index=pd.Index(td.index, name="run"),
        ),
        canonical=canonical,
        reduction={"alpha": alpha, "removed": terms.removed} if terms.reduce else None,
        order=order, blocks=blocks,
        sequential_anova=sequential_table(coded, eta, exps, factors, None if blk is None else blk.D,
                                          None if blk is None else blk.column, lof),
    )
    import statsmodels

    info = td.info(created=created_stamp(statsmodels=statsmodels.__version__),
                   study_hash=study_hash, question=question)
    surface = ResponseSurface(info, model)
    if not np.isnan(canonical["stationary_coded"][factors[0]]):
        xs = canonical["stationary_natural"]
        canonical["predicted"] = float(surface.predict(**xs))
    else:
        canonical["predicted"] = float("nan")
    surface.canonical["predicted"] = canonical["predicted"]
    return surface


__all__ = ["KIND", "fit_quadratic", "canonical_analysis", "check_options", "OPTIONS", "INTERCEPT"]

#: The registry entry of the paper's kind (see :data:`surrogate.kinds.KINDS`).
KIND = KindSpec(ResponseSurface, fit_quadratic, OPTIONS, check_options)
