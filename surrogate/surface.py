"""The fitted response surface: prediction, intervals, inversion, validation.

A :class:`ResponseSurface` holds only arrays and tables (coded coefficients, their
covariance, residual variance and degrees of freedom, the coding); it never keeps
a statsmodels object, so a surface read back from JSON predicts, gives intervals
and inverts exactly like the one that was fitted.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import pandas as pd
from scipy import special, stats

from surrogate.errors import SurrogateError
from surrogate import inversion as inv
from surrogate._polynomial import term_names, to_coded, to_natural

#: Thresholds of :attr:`ResponseSurface.adequacy` (documented in docs/surrogate.md).
ADEQUACY_THRESHOLDS: dict[str, float] = {
    "pred_r2_min": 0.80,  # predicted R² (PRESS) below this: the model predicts new runs poorly
    "r2_gap_max": 0.20,  # adjusted minus predicted R² above this: over-fitted (Design-Expert's rule)
    "lof_alpha": 0.05,  # lack-of-fit p-value below this: the quadratic misses real curvature
    "validation_rmse_pct_max": 5.0,  # held-out RMSE, % of the fitted response range
    "validation_max_err_pct_max": 15.0,  # held-out largest error, % of the fitted response range
}

_TRANSFORMS = (None, "log", "boxcox")
# Fixed factors this far outside [-1, 1] (coded) count as extrapolation; less is rounding.
_EXTRAP_TOL = 1e-9
# Grid resolution of the bracketed solve for the conservative (bounded) limit.
# 64 steps, then 42 halvings: 2/64/2^42 < 1e-14 in coded units.
_BOUND_GRID = 65
_BISECTIONS = 42
_BOUND_CHUNK = 1 << 14


class ResponseSurface:
    """A second-order polynomial response surface in coded units.

    Built by :func:`surrogate.fit` or :func:`surrogate.load`; the constructor only
    stores its arguments.

    Attributes
    ----------
    factors : list of str
        Factor names, in model order.
    response : str
        Response name; ``response_unit`` its unit (default ``"N"``).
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

    def __init__(
        self,
        *,
        factors: list[str],
        response: str,
        response_unit: str,
        coding: Mapping[str, tuple[float, float]],
        units: Mapping[str, str],
        exponents: np.ndarray,
        params: np.ndarray,
        cov_params: np.ndarray,
        scale: float,
        df_resid: int,
        transform: str | None,
        boxcox_lambda: float | None,
        coefficients: pd.DataFrame,
        natural_coefficients: pd.DataFrame,
        anova: pd.DataFrame,
        stats: dict,
        influence: pd.DataFrame,
        canonical: dict,
        response_range: tuple[float, float],
        coding_source: str = "given",
        reduction: dict | None = None,
        study_hash: str | None = None,
        created: dict | None = None,
        validation: dict | None = None,
        limit_check: list | None = None,
    ):
        self.factors = list(factors)
        self.response = response
        self.response_unit = response_unit
        self.coding = {f: (float(coding[f][0]), float(coding[f][1])) for f in self.factors}
        self.units = {f: str(units.get(f, "") or "") for f in self.factors}
        self.units[response] = response_unit
        self.exponents = np.asarray(exponents, dtype=int)
        self.params = np.asarray(params, dtype=float)
        self.cov_params = np.asarray(cov_params, dtype=float)
        self.scale = float(scale)
        self.df_resid = int(df_resid)
        self.transform = transform
        self.boxcox_lambda = None if boxcox_lambda is None else float(boxcox_lambda)
        self.coefficients = coefficients
        self.natural_coefficients = natural_coefficients
        self.anova = anova
        self.stats = stats
        self.influence = influence
        self.canonical = canonical
        self.response_range = (float(response_range[0]), float(response_range[1]))
        self.coding_source = coding_source
        self.reduction = reduction
        self.study_hash = study_hash
        self.created = created or {}
        self.validation = validation
        self.limit_check = limit_check
        self._low = np.array([self.coding[f][0] for f in self.factors])
        self._high = np.array([self.coding[f][1] for f in self.factors])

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
            return special.boxcox(y, self.boxcox_lambda)

    def _inverse(self, eta):
        """Model scale -> response (back-transform; monotone increasing)."""
        eta = np.asarray(eta, dtype=float)
        if self.transform is None:
            return eta
        if self.transform == "log":
            return np.exp(eta)
        return special.inv_boxcox(eta, self.boxcox_lambda)

    def _values(self, data, kwargs: dict, names: list[str]) -> dict[str, np.ndarray]:
        """Numeric arrays for ``names`` from a DataFrame/mapping or keywords."""
        if data is not None and kwargs:
            raise SurrogateError(
                "give factor values either as a DataFrame or as keywords, not both "
                f"(keywords: {sorted(kwargs)})"
            )
        source = kwargs if data is None else data
        if isinstance(source, pd.DataFrame):
            keys = list(source.columns)
        elif isinstance(source, Mapping):
            keys = list(source.keys())
        else:
            raise SurrogateError(
                f"factor values must be a DataFrame or a mapping, got {type(source).__name__}"
            )
        if data is None:
            unknown = [k for k in keys if k not in names]
            if unknown:
                raise SurrogateError(
                    f"unknown factor {unknown[0]!r}; expected values for {names}"
                )
        missing = [n for n in names if n not in keys]
        if missing:
            raise SurrogateError(
                f"missing value for factor {missing[0]!r}; expected values for {names}"
            )
        out = {}
        for n in names:
            try:
                out[n] = np.asarray(source[n], dtype=float)
            except (TypeError, ValueError):
                raise SurrogateError(
                    f"factor {n!r} must be numeric, got {source[n]!r}"
                ) from None
        return out

    def _coded(self, values: Mapping[str, np.ndarray]) -> list[np.ndarray]:
        arrays = np.broadcast_arrays(*(values[f] for f in self.factors))
        return [
            to_coded(a, self._low[i], self._high[i]) for i, a in enumerate(arrays)
        ]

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
    def predict(self, df_or_none: pd.DataFrame | Mapping | None = None, **factors) -> np.ndarray:
        """Predicted response.

        Parameters
        ----------
        df_or_none : DataFrame or mapping, optional
            Columns named after every factor (other columns are ignored).
        **factors : float or array_like
            Otherwise, one keyword per factor (use ``**{"lambda": ...}`` for names
            that are not identifiers); arrays broadcast against each other and
            against scalars.

        Returns
        -------
        ndarray
            Broadcast shape of the inputs (``(n_rows,)`` for a DataFrame) [response unit].
        """
        values = self._values(df_or_none, factors, self.factors)
        return self._inverse(self._eta(self._coded(values)))

    def _variance_of_fit(self, coded: list[np.ndarray]) -> np.ndarray:
        cols = self._terms_at(coded)
        X = np.stack([c.ravel() for c in cols], axis=1)
        v = np.einsum("ij,jk,ik->i", X, self.cov_params, X)
        return np.maximum(v, 0.0).reshape(cols[0].shape)

    def predict_interval(
        self,
        df_or_none: pd.DataFrame | Mapping | None = None,
        *,
        kind: str = "confidence",
        level: float = 0.95,
        **factors,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Two-sided confidence interval of the mean, or prediction interval of a new run.

        Parameters
        ----------
        df_or_none, **factors
            As in :meth:`predict`.
        kind : {"confidence", "prediction"}
        level : float
            Coverage in (0, 1).

        Returns
        -------
        low, high : ndarray
            Same shape as :meth:`predict` [response unit]; computed on the model
            scale and back-transformed when a transform is used.
        """
        if kind not in ("confidence", "prediction"):
            raise SurrogateError(f"kind must be 'confidence' or 'prediction', got {kind!r}")
        level = _check_level(level, "level")
        if self.df_resid <= 0:
            raise SurrogateError("no residual degrees of freedom: intervals cannot be computed")
        coded = self._coded(self._values(df_or_none, factors, self.factors))
        eta = self._eta(coded)
        var = self._variance_of_fit(coded)
        if kind == "prediction":
            var = var + self.scale
        half = stats.t.ppf(0.5 + 0.5 * level, self.df_resid) * np.sqrt(var)
        return self._inverse(eta - half), self._inverse(eta + half)

    # --------------------------------------------------------------- inversion
    def _prepare(self, name: str, fixed: dict):
        if name not in self.factors:
            raise SurrogateError(f"unknown factor {name!r} to solve for; factors are {self.factors}")
        if name in fixed:
            raise SurrogateError(f"factor {name!r} is solved for and cannot also be fixed")
        others = [f for f in self.factors if f != name]
        values = self._values(None, fixed, others)
        for f, v in values.items():
            if not np.all(np.isfinite(v)):
                raise SurrogateError(f"factor {f!r} must be finite, got {fixed[f]!r}")
        k = self.factors.index(name)
        scalar = all(v.ndim == 0 for v in values.values())
        values[name] = np.asarray(0.5 * (self._low[k] + self._high[k]))
        coded = self._coded(values)
        shape = coded[0].shape
        extrap = np.zeros(shape, dtype=bool)
        outside = []
        for i, f in enumerate(self.factors):
            if i == k:
                continue
            o = np.abs(coded[i]) > 1.0 + _EXTRAP_TOL
            if np.any(o):
                outside.append(f)
            extrap |= o
        return k, coded, shape, scalar, extrap, outside

    def _free_quadratic(self, k: int, coded: list[np.ndarray]):
        """Coefficients ``a, b, c`` of eta as a quadratic in coded factor ``k``, and the monomials."""
        cols = self._terms_at(coded, skip=k)
        coef = [np.zeros(cols[0].shape) for _ in range(3)]
        for b, col, e in zip(self.params, cols, self.exponents[:, k]):
            if e > 2:  # pragma: no cover - only quadratic models are fitted
                raise SurrogateError("inversion needs a model at most quadratic in each factor")
            coef[e] = coef[e] + b * col
        return coef[2], coef[1], coef[0], cols

    def _target(self, target, shape):
        try:
            t = np.asarray(target, dtype=float)
        except (TypeError, ValueError):
            raise SurrogateError(f"target must be a number, got {target!r}") from None
        if not np.all(np.isfinite(t)):
            raise SurrogateError(f"target must be finite, got {target!r}")
        if self.transform is not None and np.any(t <= 0):
            raise SurrogateError(
                f"target must be positive for a {self.transform} transformed response, got {target!r}"
            )
        g = self._forward(t)
        return np.broadcast_to(g, np.broadcast_shapes(g.shape, shape)), t.ndim == 0

    def _u_to_natural(self, u, k):
        z = to_natural(u, self._low[k], self._high[k])
        # The ends of the range are reported exactly as given, not as c ± h.
        z = np.where(u == -1.0, self._low[k], z)
        return np.where(u == 1.0, self._high[k], z)

    def _describe_extrapolation(self, outside: list[str]) -> str:
        parts = [f"{f} outside [{self.coding[f][0]:g}, {self.coding[f][1]:g}]" for f in outside]
        return "extrapolation: " + ", ".join(parts) + "; "

    def _statuses(self, code, extrap, statuses, reasons, scalar, outside):
        outcome = statuses[code]
        if scalar:
            status = inv.EXTRAPOLATION if bool(extrap) else str(outcome)
            reason = str(reasons[code])
            if bool(extrap):
                reason = self._describe_extrapolation(outside) + reason
            return status, reason, str(outcome)
        n = len(statuses)
        full = np.concatenate([statuses, np.full(n, inv.EXTRAPOLATION, dtype=object)])
        why = np.concatenate([reasons, np.array([inv._EXTRA_REASON + r for r in reasons], dtype=object)])
        idx = code + n * extrap
        return full[idx], why[idx], outcome

    def _against_target(self, name, target, fixed):
        """The free quadratic of ``name`` and the target, broadcast together (limit, window)."""
        k, coded, shape, scalar, extrap, outside = self._prepare(name, fixed)
        g, t_scalar = self._target(target, shape)
        a, b, c, cols = self._free_quadratic(k, coded)
        a, b, c, g = np.broadcast_arrays(a, b, c, g)
        return k, a, b, c, g, cols, scalar and t_scalar, np.broadcast_to(extrap, a.shape), outside

    def limit(
        self,
        name: str,
        target: float | np.ndarray = 120.0,
        *,
        confidence: float | None = None,
        side: str = "upper",
        **fixed,
    ) -> inv.LimitResult:
        """Largest value of factor ``name`` in its range whose prediction stays <= ``target``.

        With ``side="lower"``, the smallest such value instead: the limit of a
        factor the response falls with (the shortest feasible motion time).

        Parameters
        ----------
        name : str
            Factor to solve for, searched over its design range ``coding[name]``.
        target : float or array_like
            Response threshold [response unit], e.g. 120 N.
        confidence : float, optional
            If given (e.g. 0.95), use the upper one-sided prediction bound at this
            confidence instead of the prediction: a conservative limit. Solved by
            a vectorised scan of the range in 64 steps refined by bisection.
        **fixed : float or array_like
            A value for every other factor; arrays broadcast (a grid of settings
            is answered at once, in closed form without ``confidence``).

        Returns
        -------
        LimitResult
            Scalars when every input is scalar, else arrays of the broadcast shape.
        """
        if side not in ("upper", "lower"):
            raise SurrogateError(f"side = {side!r}: allowed 'upper' (largest value) or 'lower' (smallest value)")
        k, a, b, c, g, cols, scalar, extrap, outside = self._against_target(name, target, fixed)
        # the lower limit is the upper limit of the mirrored range, u -> -u
        mirror = -1.0 if side == "lower" else 1.0
        if confidence is None:
            u, code = inv.limit_coded(a, mirror * b, c - g)
            bound = np.full(a.shape, np.nan)
        else:
            level = _check_level(confidence, "confidence")
            u, code, bound_eta = self._limit_bounded(k, a, b, c, g, cols, level, mirror)
            bound = self._inverse(bound_eta)
        u = mirror * u
        value = self._u_to_natural(u, k)
        # the quadratic in u is the model itself: no second pass over the terms
        predicted = self._inverse(a * u * u + b * u + c)
        statuses, reasons = ((inv.LIMIT_STATUSES, inv.LIMIT_REASONS) if side == "upper"
                             else (inv.LIMIT_STATUSES_LOWER, inv.LIMIT_REASONS_LOWER))
        status, reason, outcome = self._statuses(code, extrap, statuses, reasons, scalar, outside)
        if scalar:
            return inv.LimitResult(float(value), float(predicted), status, reason, outcome, float(bound))
        return inv.LimitResult(value, predicted, status, reason, outcome, bound)

    def _limit_bounded(self, k, a, b, c, g, cols, level, mirror=1.0):
        """Largest u with eta(u) + t sqrt(s² + x(u)' C x(u)) <= g, vectorised.

        ``mirror=-1`` solves in the mirrored variable -u (the odd powers of u
        change sign): the caller negates the answer for the smallest u.
        """
        if self.df_resid <= 0:
            raise SurrogateError("no residual degrees of freedom: a prediction bound cannot be computed")
        tq = stats.t.ppf(level, self.df_resid)
        e = self.exponents[:, k]
        W = np.stack([np.broadcast_to(col, a.shape).ravel() for col in cols], axis=1)
        # x(u)' C x(u) is a quartic in u: collect its coefficients once per point.
        pair = e[:, None] + e[None, :]
        q = [np.einsum("ij,jk,ik->i", W, np.where(pair == d, self.cov_params, 0.0), W)
             for d in range(5)]
        q = [qd * mirror**d for d, qd in enumerate(q)]
        A, B, Cc, G = (v.ravel() for v in (a, mirror * b, c, g))

        def h(u, sl):
            # u has shape (m,) or (m, n_grid); per-point coefficients broadcast over the grid
            ex = (slice(None),) + (None,) * (u.ndim - 1)
            var = q[4][sl][ex]
            for d in (3, 2, 1, 0):  # Horner
                var = var * u + q[d][sl][ex]
            eta = (A[sl][ex] * u + B[sl][ex]) * u + Cc[sl][ex]
            return eta + tq * np.sqrt(np.maximum(var, 0.0) + self.scale) - G[sl][ex]

        n = A.size
        u_out = np.full(n, np.nan)
        code = np.full(n, 3)
        bound = np.full(n, np.nan)
        grid = np.linspace(-1.0, 1.0, _BOUND_GRID)
        for start in range(0, n, _BOUND_CHUNK):
            sl = slice(start, min(n, start + _BOUND_CHUNK))
            m = sl.stop - sl.start
            fg = h(np.broadcast_to(grid, (m, grid.size)), sl)
            ok = fg <= 0.0
            hi_ok = ok[:, -1]
            # last feasible grid point below an infeasible one (the highest such crossing)
            idx = np.where(ok[:, :-1] & ~ok[:, 1:], np.arange(grid.size - 1), -1).max(axis=1)
            lo_u = np.where(idx >= 0, grid[np.maximum(idx, 0)], np.nan)
            hi_u = np.where(idx >= 0, grid[np.maximum(idx, 0) + 1], np.nan)
            found = ~hi_ok & (idx >= 0)
            for _ in range(_BISECTIONS):
                mid = 0.5 * (lo_u + hi_u)
                fm = h(np.where(found, mid, 0.0), sl)
                feas = fm <= 0.0
                lo_u = np.where(found & feas, mid, lo_u)
                hi_u = np.where(found & ~feas, mid, hi_u)
            u = np.where(hi_ok, 1.0, np.where(found, lo_u, np.nan))
            u_out[sl] = u
            code[sl] = np.where(hi_ok, np.where(ok.all(axis=1), 1, 2), np.where(found, 0, 3))
            fb = h(np.where(np.isnan(u), 0.0, u), sl)
            bound[sl] = np.where(np.isnan(u), np.nan, fb + G[sl])
        return u_out.reshape(a.shape), code.reshape(a.shape), bound.reshape(a.shape)

    def window(self, name: str, target: float | np.ndarray = 120.0, **fixed) -> inv.WindowResult:
        """Interval(s) of factor ``name`` in its range where the prediction is <= ``target``.

        A quadratic gives at most two intervals. Parameters as in :meth:`limit`.

        Returns
        -------
        WindowResult
        """
        k, a, b, c, g, _, scalar, extrap, outside = self._against_target(name, target, fixed)
        iv, code, n = inv.window_coded(a, b, c - g)
        iv = self._u_to_natural(iv, k)
        status, reason, outcome = self._statuses(
            code, extrap, inv.WINDOW_STATUSES, inv.WINDOW_REASONS, scalar, outside
        )
        if scalar:
            pieces = tuple(
                (float(lo), float(hi)) for lo, hi in iv if not np.isnan(lo)
            )
            return inv.WindowResult(pieces, status, reason, outcome, int(n))
        return inv.WindowResult(iv, status, reason, outcome, n)

    def optimum(self, name: str, **fixed) -> inv.OptimumResult:
        """Value of factor ``name`` in its range that minimises the prediction.

        Parameters
        ----------
        name : str
        **fixed : float or array_like
            A value for every other factor.

        Returns
        -------
        OptimumResult
            ``status`` is ``"inside"`` at the vertex of the quadratic, ``"boundary"``
            at the better end of the range, ``"extrapolation"`` when a fixed factor
            is outside its range.
        """
        k, coded, shape, scalar, extrap, outside = self._prepare(name, fixed)
        a, b, c, _ = self._free_quadratic(k, coded)
        u, code = inv.optimum_coded(a, b, c)
        value = self._u_to_natural(u, k)
        predicted = self._inverse(a * u * u + b * u + c)
        status, reason, outcome = self._statuses(
            code, extrap, inv.OPTIMUM_STATUSES, inv.OPTIMUM_REASONS, scalar, outside
        )
        if scalar:
            return inv.OptimumResult(float(value), float(predicted), status, reason, outcome)
        return inv.OptimumResult(value, predicted, status, reason, outcome)

    # -------------------------------------------------------------- validation
    def validate(self, data: pd.DataFrame) -> dict[str, Any]:
        """Out-of-sample accuracy on held-out runs; stored in :attr:`validation`.

        Parameters
        ----------
        data : DataFrame
            Columns for every factor and the response; rows with a NaN there
            (failed runs) are dropped.

        Returns
        -------
        dict
            n, n_dropped, rmse, max_abs_error, mean_abs_error, r2 (out of sample,
            about the held-out mean), and rmse / max error as a percentage of the
            fitted response range [response unit for the errors].
        """
        if not isinstance(data, pd.DataFrame):
            raise SurrogateError(f"validation data must be a DataFrame, got {type(data).__name__}")
        cols = self.factors + [self.response]
        missing = [c for c in cols if c not in data.columns]
        if missing:
            raise SurrogateError(f"validation data lacks column {missing[0]!r}; needs {cols}")
        try:
            num = data[cols].apply(pd.to_numeric, errors="coerce").astype(float)
        except (TypeError, ValueError) as exc:  # pragma: no cover - to_numeric coerces
            raise SurrogateError(f"validation data is not numeric: {exc}") from None
        keep = num.notna().all(axis=1)
        num = num[keep]
        if len(num) == 0:
            raise SurrogateError("validation data has no complete rows (all responses NaN?)")
        y = num[self.response].to_numpy()
        err = y - self.predict(num[self.factors])
        span = self.response_range[1] - self.response_range[0]
        sst = float(np.sum((y - y.mean()) ** 2))
        rmse = float(np.sqrt(np.mean(err ** 2)))
        maxe = float(np.max(np.abs(err)))
        result = {
            "n": int(len(y)),
            "n_dropped": int((~keep).sum()),
            "rmse": rmse,
            "max_abs_error": maxe,
            "mean_abs_error": float(np.mean(np.abs(err))),
            "r2": float(1.0 - np.sum(err ** 2) / sst) if len(y) > 1 and sst > 0 else float("nan"),
            "rmse_pct_of_range": 100.0 * rmse / span if span > 0 else float("nan"),
            "max_abs_error_pct_of_range": 100.0 * maxe / span if span > 0 else float("nan"),
        }
        self.validation = result
        return result

    @property
    def adequacy(self) -> str:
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
        if v:
            if v["rmse_pct_of_range"] > th["validation_rmse_pct_max"]:
                problems.append(
                    f"validation RMSE is {v['rmse_pct_of_range']:.1f}% of the response range"
                    f" (> {th['validation_rmse_pct_max']:g}%)"
                )
            if v["max_abs_error_pct_of_range"] > th["validation_max_err_pct_max"]:
                problems.append(
                    f"largest validation error is {v['max_abs_error_pct_of_range']:.1f}% of the"
                    f" response range (> {th['validation_max_err_pct_max']:g}%)"
                )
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
    def summary(self) -> str:
        """Text report in the layout of Design-Expert / R rsm (see :mod:`surrogate._summary`)."""
        from surrogate._summary import summary_text

        return summary_text(self)

    def save(self, path) -> None:
        """Write the surface as self-describing JSON (format in ``docs/surrogate.md``)."""
        from surrogate._persistence import save

        save(self, path)


def _check_level(level, what: str) -> float:
    try:
        lv = float(level)
    except (TypeError, ValueError):
        raise SurrogateError(f"{what} must be a number in (0, 1), got {level!r}") from None
    if not 0.0 < lv < 1.0:
        raise SurrogateError(f"{what} must be in (0, 1), got {level!r}")
    return lv
