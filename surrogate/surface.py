"""The paper's kind, ``"quadratic"``: a second-order polynomial response surface.

A :class:`ResponseSurface` holds only arrays and tables (a :class:`QuadraticFit`:
coded coefficients, their covariance, residual variance and degrees of freedom,
and the fit's statistics); it never keeps a statsmodels object, so a surface read
back from JSON predicts, gives intervals and inverts exactly like the one that
was fitted. With every factor but one fixed it is a quadratic in the free one, so
``limit``, ``window`` and ``optimum`` have closed forms (:mod:`surrogate.inversion`).
It is fitted by :mod:`surrogate._fit` and written by :meth:`_document` with the
helpers of :mod:`surrogate._jsonio`; this module imports neither the fitting nor
the file reading.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pandas as pd

from surrogate import _jsonio, _schema
from surrogate.quantiles import t_ppf
from surrogate._polynomial import term_names
from surrogate.blocks import block_map, block_weights
from surrogate.base import Surrogate, SurrogateInfo, info_from_document, load_validation
from surrogate.errors import SurrogateError
from surrogate._surface_inversion import QuadraticInversion

#: Thresholds of :attr:`ResponseSurface.adequacy` (documented in docs/surrogate.md).
ADEQUACY_THRESHOLDS: dict[str, float] = {
    "pred_r2_min": 0.80,  # predicted R² (PRESS) below this: the model predicts new runs poorly
    "r2_gap_max": 0.20,  # adjusted minus predicted R² above this: over-fitted (Design-Expert's rule)
    "lof_alpha": 0.05,  # lack-of-fit p-value below this: the quadratic misses real curvature
    "validation_rmse_pct_max": 5.0,  # held-out RMSE, % of the fitted response range
    "validation_max_err_pct_max": 15.0,  # held-out largest error, % of the fitted response range
}

CODING_RULE = "coded = (natural - (low + high) / 2) / ((high - low) / 2)"
# Statistics that are floats (null in the file means NaN); others may be null.
_FLOAT_STATS = ("r2", "adj_r2", "pred_r2", "press", "rmse", "mean", "cv_percent",
                "f_value", "f_pvalue", "alpha")


@dataclass(frozen=True)
class QuadraticFit:
    """The fitted state of a quadratic surface (coded units), as stored in the JSON file.

    Attributes
    ----------
    exponents : ndarray of int, shape (n_terms, n_factors)
        Exponent of each factor in each term.
    params : ndarray, shape (n_terms,)
        Coded coefficients (on the transformed scale when a transform is used).
    cov_params : ndarray, shape (n_terms, n_terms)
        Covariance of ``params``.
    scale : float
        Residual variance s² (transformed scale); ``df_resid`` its degrees of freedom.
    df_resid : int
    transform : None, "log" or "boxcox"
        Response transform; ``boxcox_lambda`` its parameter.
    boxcox_lambda : float or None
    coefficients, natural_coefficients : DataFrame
        Indexed by term: coef, std_err, t, p_value, ci_low, ci_high (coded and natural units).
    anova : DataFrame
        sum_sq, df, mean_sq, F, p_value per term (Type III) and model, residual,
        lack of fit and pure error (when estimable) and total.
    stats : dict
        n, p, df_resid, r2, adj_r2, pred_r2, press, rmse, cv_percent, mean,
        lack_of_fit (dict or None), lack_of_fit_note and more.
    influence : DataFrame
        Per run: observed, fitted, residual, leverage, cooks_d, studentized, studentized_external.
    canonical : dict
        Stationary point (coded and natural), predicted response there,
        eigenvalues, eigenvectors, kind, inside.
    reduction : dict or None
        ``{alpha, removed}`` of the backward elimination.
    order : str
        The fitted model order: "quadratic", "first-order" or "interaction".
    blocks : dict or None
        Block effects (``fit(..., block=)``): column, levels, reference level,
        effects, runs per level, ``at`` (the level predicted at; None: averaged
        with equal weights) and the full coefficients and covariance.
    sequential_anova : DataFrame or None
        rsm's sequential table (Block, FO, TWI, PQ, residual, lack of fit, pure error).
    """

    exponents: np.ndarray
    params: np.ndarray
    cov_params: np.ndarray
    scale: float
    df_resid: int
    transform: str | None
    boxcox_lambda: float | None
    coefficients: pd.DataFrame
    natural_coefficients: pd.DataFrame
    anova: pd.DataFrame
    stats: dict
    influence: pd.DataFrame
    canonical: dict
    reduction: dict | None = None
    order: str = "quadratic"
    blocks: dict | None = None
    sequential_anova: pd.DataFrame | None = None


class _CanonicalRecord(dict):
    """The stored canonical analysis (a dict, threshold 0) that is also callable.

    ``rs.canonical["kind"]`` reads the record of the fit; ``rs.canonical(threshold=...)``
    runs :func:`surrogate.canonical.canonical` with rsm's threshold rule.
    """

    def __init__(self, record, surface):
        super().__init__(record)
        self._surface = surface

    def __call__(self, threshold: float | None = None):
        from surrogate.canonical import canonical

        return canonical(self._surface, threshold)


class ResponseSurface(QuadraticInversion, Surrogate):
    """A second-order polynomial response surface in coded units (kind ``"quadratic"``).

    Built by :func:`surrogate.fit` or :func:`surrogate.load`; the constructor only
    stores its arguments (a :class:`~surrogate.base.SurrogateInfo` and a
    :class:`QuadraticFit`). The attributes below mirror the fitted state.

    Attributes
    ----------
    factors : list of str
        Factor names, in model order.
    response : str
        Response name; ``response_unit`` its unit (``""`` when unknown).
    coding : dict of str to (float, float)
        Factor -> ``(low, high)`` natural values mapped to coded -1 / +1. This is
        also the design range used by the inversion methods.
    units : dict of str to str
        Factor -> unit string (``""`` when unknown), and the response's name ->
        ``response_unit``.
    terms : list of str
        Readable term names (``"Intercept"``, ``"a"``, ``"a*b"``, ``"a^2"``).
    exponents : ndarray of int, shape (n_terms, n_factors)
        Exponent of each factor in each term.
    params : ndarray, shape (n_terms,)
        Coded coefficients (on the transformed scale when a transform is used).
    cov_params : ndarray, shape (n_terms, n_terms)
        Covariance of ``params``.
    scale : float
        Residual variance s² (transformed scale); ``df_resid`` its degrees of freedom.
    transform : None, "log" or "boxcox"
        Response transform; ``boxcox_lambda`` its parameter.
    coefficients, natural_coefficients : DataFrame
        Indexed by term: coef, std_err, t, p_value, ci_low, ci_high (coded and
        natural units).
    anova : DataFrame
        sum_sq, df, mean_sq, F, p_value per term (partial, Type III) and for the
        model, residual, lack of fit and pure error (when estimable) and total.
    stats : dict
        n, p, df_resid, r2, adj_r2, pred_r2, press, rmse, cv_percent, mean,
        lack_of_fit (dict or None), lack_of_fit_note and more.
    influence : DataFrame
        Per run: observed, fitted, residual, leverage, cooks_d, studentized,
        studentized_external.
    canonical : dict
        Stationary point (coded and natural), predicted response there,
        eigenvalues, eigenvectors, kind, inside.
    validation : dict or None
        Out-of-sample check, see :meth:`validate`.
    limit_check : list or None
        Set by the DOE engine (surrogate limit against the simulator's); stored as is.
    """

    kind: ClassVar[str] = "quadratic"
    supports: ClassVar[dict[str, bool]] = {"std": True, "interval": True, "closed_form": True}
    html_statistics: ClassVar[tuple] = (
        ("p", "terms", ""), ("r2", "R²", ""), ("adj_r2", "adjusted R²", ""),
        ("pred_r2", "predicted R² (PRESS)", ""), ("rmse", "residual standard error", "response"),
        ("cv_percent", "C.V.", "%"), ("press", "PRESS", ""))

    def __init__(self, info: SurrogateInfo, model: QuadraticFit, *, validation: dict | None = None,
                 limit_check: list | None = None):
        super().__init__(info, validation=validation, limit_check=limit_check)
        self.model = model
        self.exponents = np.asarray(model.exponents, dtype=int)
        self.params = np.asarray(model.params, dtype=float)
        self.cov_params = np.asarray(model.cov_params, dtype=float)
        self.scale = float(model.scale)
        self.df_resid = int(model.df_resid)
        self.transform = model.transform
        self.boxcox_lambda = None if model.boxcox_lambda is None else float(model.boxcox_lambda)
        self.coefficients = model.coefficients
        self.natural_coefficients = model.natural_coefficients
        self.anova = model.anova
        self.stats = model.stats
        self.influence = model.influence
        self.canonical = _CanonicalRecord(model.canonical, self)
        self.reduction = model.reduction
        self.model_order = model.order
        self.blocks = model.blocks
        self.sequential_anova = model.sequential_anova

    # ------------------------------------------------------- paths and ridges
    def canonical_path(self, dist=None, which: int | None = None, descent: bool = False,
                       threshold: float | None = None) -> pd.DataFrame:
        """rsm's canonical path along an eigenvector, see :func:`surrogate.canonical.canonical_path`."""
        from surrogate.canonical import canonical_path

        return canonical_path(self, dist, which=which, descent=descent, threshold=threshold)

    def steepest(self, dist=None, ascent: bool = True) -> pd.DataFrame:
        """Path of steepest ascent or descent, see :func:`surrogate.canonical.steepest`."""
        from surrogate.canonical import steepest

        return steepest(self, dist, ascent=ascent)

    def ridge(self, radii=None, ascent: bool = True) -> pd.DataFrame:
        """Ridge analysis (best prediction on spheres), see :func:`surrogate.canonical.ridge`."""
        from surrogate.canonical import ridge

        return ridge(self, radii, ascent=ascent)

    def _stores_sequential(self) -> bool:
        # the plain quadratic's file holds what its partial ANOVA already says: its sequential
        # table is on the fitted object only, so a file and its pinned bytes do not grow with it
        return self.model_order != "quadratic" or self.blocks is not None

    def at_block(self, level=None) -> "ResponseSurface":
        """The same fit predicting at block ``level`` (None: averaged over the blocks).

        Only the intercept and its covariance change (``b0 + effect of level``,
        or ``b0 +`` the mean effect with equal weights); every method -
        predictions, intervals, limits, windows, optima, canonical analysis - then
        works for that block.
        """
        from dataclasses import replace

        if self.blocks is None:
            raise SurrogateError("this surface was fitted without blocks (fit(..., block=COLUMN))")
        levels = list(self.blocks["levels"])
        n, nb = len(self.exponents), len(levels) - 1
        if level is not None:
            level = str(level)
            if level not in levels:
                raise SurrogateError(f"block {level!r} is not a level of {self.blocks['column']!r}; "
                                     f"levels are {levels}")
        L = block_map(n, nb, block_weights(levels, level))
        beta_full = np.asarray(self.blocks["params_full"], dtype=float)
        cov_full = np.asarray(self.blocks["covariance_full"], dtype=float)
        can = dict(self.model.canonical)
        model = replace(self.model, params=L @ beta_full, cov_params=L @ cov_full @ L.T,
                        blocks={**self.blocks, "at": level}, canonical=can)
        out = type(self)(self.info, model, validation=self.validation, limit_check=self.limit_check)
        xs = can["stationary_natural"]
        if not any(np.isnan(v) for v in xs.values()):
            can["predicted"] = out.canonical["predicted"] = float(out.predict(**xs))
        return out

    # ------------------------------------------------------------------ basics
    @property
    def terms(self) -> list[str]:
        """Readable term names, in the order of :attr:`params`."""
        return term_names(self.exponents, self.factors)

    def __repr__(self) -> str:
        return (
            f"ResponseSurface(response={self.response!r}, factors={self.factors!r}, "
            f"terms={len(self.terms)}, transform={self.transform!r})"
        )

    def _forward(self, y):
        """Response -> model scale (the transform)."""
        y = np.asarray(y, dtype=float)
        if self.transform is None:
            return y
        with np.errstate(divide="ignore", invalid="ignore"):
            if self.transform == "log":
                return np.log(y)
            from scipy import special

            return special.boxcox(y, self.boxcox_lambda)

    def _inverse(self, eta):
        """Model scale -> response (back-transform; monotone increasing)."""
        eta = np.asarray(eta, dtype=float)
        if self.transform is None:
            return eta
        if self.transform == "log":
            return np.exp(eta)
        from scipy import special

        return special.inv_boxcox(eta, self.boxcox_lambda)

    def _terms_at(self, coded: list[np.ndarray], skip: int | None = None) -> list[np.ndarray]:
        """Value of every term's monomial, leaving out factor ``skip``.

        Columns without any factor are read-only broadcast views of 1.0 (no memory).
        """
        shape = np.broadcast_shapes(*(c.shape for c in coded)) if coded else ()
        squares: dict[int, np.ndarray] = {}
        cols = []
        for row in self.exponents:
            col = None
            for i, e in enumerate(row):
                if not e or i == skip:
                    continue
                if e == 1:
                    part = coded[i]
                elif e == 2:
                    if i not in squares:
                        squares[i] = coded[i] * coded[i]
                    part = squares[i]
                else:  # pragma: no cover - only quadratic models are fitted
                    part = coded[i] ** e
                col = part if col is None else col * part
            cols.append(np.broadcast_to(1.0 if col is None else col, shape))
        return cols

    def _eta(self, coded: list[np.ndarray]) -> np.ndarray:
        cols = self._terms_at(coded)
        eta = np.zeros_like(cols[0])
        for b, col in zip(self.params, cols):
            eta = eta + b * col
        return eta

    # -------------------------------------------------------------- prediction
    def _predict(self, coded: list[np.ndarray]) -> np.ndarray:
        return self._inverse(self._eta(coded))

    def _variance_of_fit(self, coded: list[np.ndarray]) -> np.ndarray:
        cols = self._terms_at(coded)
        X = np.stack([c.ravel() for c in cols], axis=1)
        v = np.einsum("ij,jk,ik->i", X, self.cov_params, X)
        return np.maximum(v, 0.0).reshape(cols[0].shape)

    def _interval(self, coded, kind, level):
        # two-sided t interval on the model scale, back-transformed
        if self.df_resid <= 0:
            raise SurrogateError("no residual degrees of freedom: intervals cannot be computed")
        eta = self._eta(coded)
        var = self._variance_of_fit(coded)
        if kind == "prediction":
            var = var + self.scale
        half = t_ppf(0.5 + 0.5 * level, self.df_resid) * np.sqrt(var)
        return self._inverse(eta - half), self._inverse(eta + half)

    def _predict_std(self, coded):
        # the standard error of the fitted mean, sqrt(x' C x)
        if self.transform is not None:
            raise SurrogateError(f"predict_std is on the response scale; this surface has a "
                                 f"{self.transform} transform: use predict_interval")
        return np.sqrt(self._variance_of_fit(coded))

    def evaluable(self, levels, component_level=None) -> dict | None:
        """The coded coefficients, their covariance, s², the transform and the t quantiles."""
        df = int(self.df_resid)
        at = (lambda lv: lv) if component_level is None else component_level
        fin = lambda a: [float(v) if np.isfinite(v) else None for v in np.asarray(a, float).ravel()]  # noqa: E731
        return {
            "type": "quadratic",
            "exponents": np.asarray(self.exponents, int).tolist(),
            "params": fin(self.params),
            "cov": [fin(r) for r in np.asarray(self.cov_params, float)],
            "s2": float(self.scale) if np.isfinite(self.scale) else 0.0,
            "transform": self.transform,
            "boxcox_lambda": self.boxcox_lambda,
            # two-sided (intervals) and one-sided (the bound) quantiles of the residual df
            "q2": {f"{lv:g}": float(t_ppf(0.5 + 0.5 * at(lv), df)) for lv in levels} if df > 0 else {},
            "q1": {f"{lv:g}": float(t_ppf(at(lv), df)) for lv in levels} if df > 0 else {},
        }

    def _bound(self, coded, level):
        if self.df_resid <= 0:
            raise SurrogateError("no residual degrees of freedom: a prediction bound cannot be computed")
        var = self._variance_of_fit(coded) + self.scale
        return self._inverse(self._eta(coded) + t_ppf(level, self.df_resid) * np.sqrt(var))

    # -------------------------------------------------------------- validation
    @property
    def fit_adequacy(self) -> str:
        """Plain-language verdict: ``"adequate ..."`` or ``"NOT adequate: <reasons>"``.

        The thresholds are :data:`ADEQUACY_THRESHOLDS`: predicted R² at least 0.80
        and within 0.20 of adjusted R²; no significant lack of fit (p >= 0.05)
        when it can be tested; and, once :attr:`validation` is set, held-out RMSE
        at most 5 % and largest held-out error at most 15 % of the fitted
        response range.
        """
        th = ADEQUACY_THRESHOLDS
        s = self.stats
        problems = []
        pr2, ar2 = s.get("pred_r2"), s.get("adj_r2")
        if pr2 is None or not np.isfinite(pr2):
            problems.append("predicted R² is not available (a run has leverage 1)")
        else:
            if pr2 < th["pred_r2_min"]:
                problems.append(f"predicted R² = {pr2:.3f} < {th['pred_r2_min']:.2f}")
            if ar2 is not None and ar2 - pr2 > th["r2_gap_max"]:
                problems.append(
                    f"adjusted R² ({ar2:.3f}) exceeds predicted R² ({pr2:.3f}) by more than {th['r2_gap_max']:.2f}"
                )
        lof = s.get("lack_of_fit")
        if lof and lof.get("p_value") is not None and lof["p_value"] < th["lof_alpha"]:
            problems.append(f"significant lack of fit (p = {lof['p_value']:.3g})")
        v = self.validation
        problems += self._validation_problems(th)
        if problems:
            return "NOT adequate: " + "; ".join(problems)
        if not v:
            return (
                f"adequate on the fit statistics (predicted R² = {pr2:.3f}); "
                "not yet checked on held-out runs"
            )
        return (
            f"adequate: validation RMSE {v['rmse_pct_of_range']:.1f}% and largest error "
            f"{v['max_abs_error_pct_of_range']:.1f}% of the response range on {v['n']} held-out runs; "
            f"predicted R² = {pr2:.3f}"
        )

    # ---------------------------------------------------------- text and file
    def _summary(self) -> str:
        """Text report in the layout of Design-Expert / R rsm (see :mod:`surrogate._summary`)."""
        from surrogate._summary import summary_text

        return summary_text(self)

    def _document(self) -> dict:
        doc = self._header()
        doc.update({
            "response": {
                "name": self.response,
                "unit": self.response_unit,
                "transform": self.transform,
                "boxcox_lambda": self.boxcox_lambda,
                "observed_range": list(self.response_range),
            },
            "factors": self._factors_doc(),
            "coding": {"source": self.coding_source, "rule": CODING_RULE},
            "model": {
                "terms": self.terms,
                "exponents": self.exponents.tolist(),
                "coefficients_coded": self.params.tolist(),
                "covariance_coded": self.cov_params.tolist(),
                "residual_variance": self.scale,
                "df_resid": self.df_resid,
                "reduction": self.reduction,
                # written only when they differ from the plain quadratic (older files unchanged)
                **({"order": self.model_order} if self.model_order != "quadratic" else {}),
                **({"blocks": self.blocks} if self.blocks is not None else {}),
            },
            "coefficients": _jsonio.table(self.coefficients),
            "natural_coefficients": _jsonio.table(self.natural_coefficients),
            "anova": _jsonio.table(self.anova),
            "statistics": self.stats,
            "influence": _jsonio.table(self.influence),
            "canonical": self.canonical,
        })
        if self.sequential_anova is not None and self._stores_sequential():
            doc["anova_sequential"] = _jsonio.table(self.sequential_anova)
        doc.update(self._trailer())
        return doc

    @classmethod
    def _from_document(cls, doc: dict) -> "ResponseSurface":
        """Rebuild from :meth:`_document` output; every field is checked first (SurrogateError)."""
        _schema.check_quadratic(doc)
        info = info_from_document(doc)
        resp, model = doc["response"], doc["model"]
        factors = list(info.factors)
        exps = np.asarray(model["exponents"], dtype=int).reshape(-1, len(factors))
        params = np.asarray(model["coefficients_coded"], dtype=float)
        cov = np.asarray(model["covariance_coded"], dtype=float)
        if params.shape != (len(exps),) or cov.shape != (len(exps), len(exps)):
            raise ValueError("coefficient and covariance shapes do not match the terms")
        if term_names(exps, factors) != list(model["terms"]):
            raise ValueError("terms do not match their exponents")
        stats_ = {k: (_jsonio.nan(v) if k in _FLOAT_STATS else v) for k, v in doc["statistics"].items()}
        canonical = dict(doc["canonical"])
        for key in ("stationary_coded", "stationary_natural"):
            canonical[key] = {k: _jsonio.nan(v) for k, v in canonical[key].items()}
        canonical["predicted"] = _jsonio.nan(canonical.get("predicted"))
        fit = QuadraticFit(
            exponents=exps, params=params, cov_params=cov,
            scale=_jsonio.nan(model["residual_variance"]), df_resid=int(model["df_resid"]),
            transform=resp.get("transform"), boxcox_lambda=resp.get("boxcox_lambda"),
            coefficients=_jsonio.untable(doc["coefficients"], "term"),
            natural_coefficients=_jsonio.untable(doc["natural_coefficients"], "term"),
            anova=_jsonio.untable(doc["anova"], "source"), stats=stats_,
            influence=_jsonio.untable(doc["influence"], "run"), canonical=canonical,
            reduction=model.get("reduction"), order=model.get("order", "quadratic"),
            blocks=model.get("blocks"),
            sequential_anova=(_jsonio.untable(doc["anova_sequential"], "source")
                              if "anova_sequential" in doc else None),
        )
        return cls(info, fit, validation=load_validation(doc), limit_check=doc.get("limit_check"))
