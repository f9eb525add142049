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
from surrogate._influence import studentized_external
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
)
from surrogate.surface import QuadraticFit, ResponseSurface
from surrogate._tables import _REPLICATE_DECIMALS, _anova, _coef_table, _lack_of_fit, canonical_analysis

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
    """The response surface of the OLS result ``res``: its tables, statistics and canonical analysis."""
    exps, names, alpha = terms.exps, terms.names, terms.alpha
    factors, coded, eta, transform = list(td.factors), td.coded, terms.eta, terms.transform
    beta = np.asarray(res.params, dtype=float)
    cov = np.asarray(res.cov_params(), dtype=float)
    blocks, beta_full, cov_full = None, None, None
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
    lev, cooks, stud, stud_ext, press = _influence_measures(res)
    stats_ = _fit_statistics(res, td, eta, df, press, (lof, lof_base, lof_note), transform, alpha)
    fitted = np.asarray(res.fittedvalues)
    canonical = canonical_analysis(beta, exps, factors, low, high)
    coefficients, natural = _coefficient_tables(beta, cov, T, df, alpha, names, blk, beta_full, cov_full)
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


def _influence_measures(res):
    """Leverage, Cook's distance, internally and externally studentized residuals, and PRESS of ``res``."""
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
    return lev, cooks, stud, stud_ext, press


def _fit_statistics(res, td: TrainingData, eta, df: int, press: float, lack_of_fit, transform, alpha) -> dict:
    """The fit's statistics (``rs.stats``): sizes, R², PRESS, RMSE, F, lack of fit (``(F test, base, note)``)."""
    lof, lof_base, lof_note = lack_of_fit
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
    return stats_


def _coefficient_tables(beta, cov, T, df: int, alpha, names, blk, beta_full, cov_full):
    """The coefficient tables in coded and natural units (``T``: coded to natural).

    With blocks, rsm's layout: the reference block's intercept, then the block
    effects, then the other terms, from the full fit ``beta_full``, ``cov_full``.
    """
    if blk is None:
        coefficients = _coef_table(beta, cov, df, alpha, names)
        natural = _coef_table(T @ beta, T @ cov @ T.T, df, alpha, names)
    else:
        # rsm's table: the intercept is the reference block's, then the block effects
        n, nb = len(names), blk.D.shape[1]
        order_ = [0] + list(range(n, n + nb)) + list(range(1, n))
        full_names = names + [block_term(blk.column, lv) for lv in blk.levels[1:]]
        Tf = np.eye(n + nb)
        Tf[:n, :n] = T
        P = np.eye(n + nb)[order_]
        shown = [full_names[i] for i in order_]
        coefficients = _coef_table(P @ beta_full, P @ cov_full @ P.T, df, alpha, shown)
        natural = _coef_table(P @ Tf @ beta_full, P @ Tf @ cov_full @ Tf.T @ P.T, df, alpha, shown)
    return coefficients, natural


__all__ = ["KIND", "fit_quadratic", "check_options", "OPTIONS", "INTERCEPT"]

#: The registry entry of the paper's kind (see :data:`surrogate.kinds.KINDS`).
KIND = KindSpec(ResponseSurface, fit_quadratic, OPTIONS, check_options)
