"""The query front of every surrogate: predictions, intervals and inversions over broadcast inputs.

:class:`QueryFront` is the part of :class:`surrogate.base.Surrogate` a user
asks questions of (:meth:`~QueryFront.predict`, :meth:`~QueryFront.predict_std`,
:meth:`~QueryFront.predict_interval`, :meth:`~QueryFront.limit`,
:meth:`~QueryFront.window`, :meth:`~QueryFront.optimum`,
:meth:`~QueryFront.limit_grid`): each checks and broadcasts its inputs, in
natural units, then calls the kind's hooks (``_predict``, ``_predict_std``,
``_interval``, ``_bound``, ``_limit``, ``_window``, ``_optimum``). A kind
without a closed form inherits the scan-plus-bisection inversion of
:mod:`surrogate.inversion`.
"""


from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

from surrogate import inversion as inv
from surrogate import results as res
from surrogate import verification
from surrogate._query_inputs import QueryInputs
from surrogate.errors import SurrogateError
from surrogate.units import display_unit

#: Default number of levels of each other factor in :meth:`Surrogate.limit_grid`.
GRID_LEVELS = 5
_GRID_COLUMNS = ("limit", "predicted", "status", "limit_conservative", "bound", "status_conservative")


class QueryFront(QueryInputs):
    """The public query methods of a surrogate (a mixin of :class:`surrogate.base.Surrogate`)."""

    # ------------------------------------------------------------- prediction
    def predict(self, df_or_none: pd.DataFrame | Mapping | np.ndarray | None = None, **factors) -> np.ndarray:
        """Predicted response.

        Parameters
        ----------
        df_or_none : DataFrame, mapping or array_like of shape (n, k), optional
            Columns named after every factor (other columns are ignored); or a
            2-D array with one column per factor in :attr:`factors` order, as
            scikit-learn estimators take ``X`` (``rs.predict(X.values)``).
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
        return self._predict(self._coded(values))

    def predict_std(self, df_or_none: pd.DataFrame | Mapping | np.ndarray | None = None,
                    **factors) -> np.ndarray:
        """Standard deviation of the prediction [response unit], same shape as :meth:`predict`."""
        self.check_support("std", "predict_std")
        values = self._values(df_or_none, factors, self.factors)
        return self._predict_std(self._coded(values))

    def predict_interval(
        self,
        df_or_none: pd.DataFrame | Mapping | np.ndarray | None = None,
        *,
        kind: str = "confidence",
        level: float = 0.95,
        **factors,
    ) -> res.IntervalResult:
        """Two-sided interval of the mean (``"confidence"``) or of a new run (``"prediction"``).

        Parameters
        ----------
        df_or_none, **factors
            As in :meth:`predict`.
        kind : {"confidence", "prediction"}
        level : float
            Coverage in (0, 1).

        Returns
        -------
        IntervalResult
            ``(low, high)``, same shape as :meth:`predict` [response unit]; it
            unpacks as that pair and names its parts: ``.low``, ``.high``,
            ``.predicted`` (the prediction there), ``.kind``, ``.level``.
        """
        self.check_support("interval", "predict_interval")
        if kind not in ("confidence", "prediction"):
            raise SurrogateError(f"kind must be 'confidence' or 'prediction', got {kind!r}")
        level = check_level(level, "level")
        coded = self._coded(self._values(df_or_none, factors, self.factors))
        low, high = self._interval(coded, kind, level)
        return res.IntervalResult(low, high, self._predict(coded), kind, level)

    # --------------------------------------------------------------- inversion
    def limit(
        self,
        name: str | None = None,
        target: float | np.ndarray | None = None,
        *,
        confidence: float | None = None,
        side: str | None = None,
        at: Mapping | None = None,
        **fixed,
    ) -> res.LimitResult:
        """Limit of factor ``name``: the end of the feasible stretch from the range's feasible end.

        With ``side="upper"`` the largest ``v`` such that the prediction meets the
        target (``<= target``) on the whole interval from the low end of the range
        to ``v`` (the first crossing: never a value beyond an infeasible band);
        ``side="lower"`` mirrors it from the high end (the smallest such value,
        for a factor the response falls with, e.g. a motion time).

        Parameters
        ----------
        name : str, optional
            Factor to solve for, searched over its design range ``coding[name]``
            [default: the stored question's ``solve``].
        target : float or array_like, optional
            Response threshold [response unit] [default: the stored question's].
        confidence : float, optional
            If given (e.g. 0.95), the condition is on the upper one-sided
            prediction bound at this confidence instead of the prediction: a
            conservative limit (``bound`` holds the bound at ``value``).
        side : {"upper", "lower"}, optional
            [default: the stored question's, else ``"upper"``].
        at : mapping of str to float or array_like, optional
            Values of the other factors by name; any name works here, including
            ``name``, ``target``, ``side``, ``confidence`` and ``at``.
        **fixed : float or array_like
            A value for every other factor (or the rest of them, with ``at``);
            arrays broadcast (a grid of settings is answered at once).

        Returns
        -------
        LimitResult
            Scalars when every input is scalar, else arrays of the broadcast
            shape; statuses in :data:`surrogate.STATUS_TEXT`.
        """
        name = self._solve_name(name)
        side = self._side(side)
        level = None
        if confidence is not None:
            self.check_support("interval", "confidence= (a conservative limit)")
            level = check_level(confidence, "confidence")
        fixed = self._merge_at(at, fixed)
        k, coded, shape, scalar, extrap, outside = self._prepare(name, fixed)
        t = self._target_value(target)
        value, predicted, code, bound = self._limit(k, coded, t, side, level)
        shape = np.shape(value)
        statuses, reasons = ((inv.LIMIT_STATUSES, inv.LIMIT_REASONS) if side == "upper"
                             else (inv.LIMIT_STATUSES_LOWER, inv.LIMIT_REASONS_LOWER))
        if level is not None:
            reasons = bound_reasons(reasons, level)
        status, reason, outcome = self._statuses(code, np.broadcast_to(extrap, shape), statuses,
                                                 reasons, scalar and t.ndim == 0, outside)
        scalar = scalar and t.ndim == 0
        query = self._query(name, fixed, shape, scalar, target=t, side=side, confidence=level)
        checked = self._verification_for(name, t, side)
        safe = np.full(shape, np.nan)
        if checked is not None and level is None:
            finite = np.isfinite(value)
            safe = np.where(finite, verification.safe_value(np.where(finite, value, 0.0),
                                                              float(checked["safe_margin"]), side), np.nan)
        trust = verification.VERIFIED if verification.is_verified(checked) else verification.UNVERIFIED
        if checked is not None or not self.verification or self.question is None:
            note = verification.statement(checked)
        else:
            q = self.question
            note = ("unverified: the simulator checked this surrogate's limit of "
                    f"{q.solve} at {q.response} = {q.target:g} {display_unit(self.response_unit)} (side {q.side}), "
                    "not this question")
        extra = {"verification": trust, "verification_note": note}
        if scalar:
            return res.LimitResult(float(value), float(predicted), status, reason, outcome, float(bound),
                                   query, safe=float(safe), **extra)
        return res.LimitResult(value, predicted, status, reason, outcome, bound, query, safe=safe, **extra)

    def safe_margin(self, name: str, target, side: str = "upper") -> float | None:
        """The relative margin of the safe limit for this question, or None when it was never verified.

        The margin applies only to the question the simulator checked (its solve
        factor, target and side); ``rs.limit(...).safe`` is the nominal limit moved by it.
        """
        v = self._verification_for(name, target, side)
        return None if v is None or v.get("safe_margin") is None else float(v["safe_margin"])

    def _verification_for(self, name: str, target, side: str) -> dict | None:
        """The verification record when the question asked is the one it was made for."""
        v, q = self.verification, self.question
        if not v or q is None or q.target is None:
            return None
        same_target = np.ndim(target) == 0 and float(target) == float(q.target)
        if name != q.solve or side != (q.side or "upper") or not same_target:
            return None
        return v

    def window(self, name: str | None = None, target: float | np.ndarray | None = None, *,
               at: Mapping | None = None, **fixed) -> res.WindowResult:
        """Interval(s) of factor ``name`` in its range where the prediction is <= ``target``.

        Parameters as in :meth:`limit` (defaults from the stored question;
        ``at=`` for factor names such as ``name`` or ``target``).

        Returns
        -------
        WindowResult
        """
        name = self._solve_name(name)
        fixed = self._merge_at(at, fixed)
        k, coded, shape, scalar, extrap, outside = self._prepare(name, fixed)
        t = self._target_value(target)
        iv, code, n = self._window(k, coded, t)
        iv = self._u_to_natural(iv, k)
        scalar = scalar and t.ndim == 0
        status, reason, outcome = self._statuses(
            code, np.broadcast_to(extrap, np.shape(code)), inv.WINDOW_STATUSES, inv.WINDOW_REASONS,
            scalar, outside)
        query = self._query(name, fixed, np.shape(code), scalar, target=t)
        if scalar:
            pieces = tuple((float(lo), float(hi)) for lo, hi in iv if not np.isnan(lo))
            return res.WindowResult(pieces, status, reason, outcome, int(n), query)
        return res.WindowResult(iv, status, reason, outcome, n, query)

    def optimum(self, name: str | None = None, *, at: Mapping | None = None,
                **fixed) -> res.OptimumResult:
        """Value of factor ``name`` in its range that minimises the prediction.

        Parameters
        ----------
        name : str, optional
            [default: the stored question's ``solve``].
        at : mapping of str to float or array_like, optional
            Values of the other factors by name (any name, e.g. ``name``).
        **fixed : float or array_like
            A value for every other factor (or the rest, with ``at``).

        Returns
        -------
        OptimumResult
            ``status`` is ``"inside"`` at an interior minimum, ``"boundary"`` at the
            better end of the range, ``"extrapolation"`` when a fixed factor is
            outside its range.
        """
        name = self._solve_name(name)
        fixed = self._merge_at(at, fixed)
        k, coded, shape, scalar, extrap, outside = self._prepare(name, fixed)
        u, predicted, code = self._optimum(k, coded)
        value = self._u_to_natural(u, k)
        status, reason, outcome = self._statuses(
            code, extrap, inv.OPTIMUM_STATUSES, inv.OPTIMUM_REASONS, scalar, outside)
        query = self._query(name, fixed, np.shape(value), scalar)
        if scalar:
            return res.OptimumResult(float(value), float(predicted), status, reason, outcome, query)
        return res.OptimumResult(value, predicted, status, reason, outcome, query)

    def limit_grid(self, solve: str | None = None, *, target: float | None = None,
                   side: str | None = None, confidence: float | None = None,
                   levels: int = GRID_LEVELS, at: Mapping | None = None, units: bool = False,
                   **ranges_or_values) -> pd.DataFrame:
        """Nominal and conservative limits of ``solve`` over a grid of the other factors.

        Parameters
        ----------
        solve, target, side
            As in :meth:`limit` (defaults from the stored question).
        confidence : float, optional
            Level of the conservative limit (upper one-sided prediction bound for
            ``side="upper"``); without it the conservative columns are NaN.
        levels : int
            Levels of each other factor not given, evenly spaced over its range.
        at : mapping of str to float or sequence of float, optional
            The same as ``**ranges_or_values`` by name (any factor name).
        units : bool
            Column headers with units (``"limit [m/s^2]"``), for display; default
            plain names with the units in ``df.attrs["units"]``.
        **ranges_or_values : float or sequence of float
            For any other factor: one value, or the values (levels) to use.

        Returns
        -------
        DataFrame
            One row per grid point (the first factor varies slowest): a column per
            other factor, ``limit`` (nominal), ``predicted`` (at it), ``status``,
            ``limit_conservative``, ``bound`` (the upper prediction bound there),
            ``status_conservative``. Units in ``df.attrs["units"]``; the question
            in ``df.attrs``.
        """
        solve = self._solve_name(solve)
        if solve not in self.factors:
            raise SurrogateError(f"unknown factor {solve!r} to solve for; factors are {self.factors}")
        side = self._side(side)
        t = float(self._target_value(target))
        if not isinstance(levels, (int, np.integer)) or levels < 1:
            raise SurrogateError(f"levels must be a positive integer, got {levels!r}")
        others = [f for f in self.factors if f != solve]
        ranges_or_values = self._merge_at(at, ranges_or_values)
        clash = [f for f in others if f in _GRID_COLUMNS]
        if clash:
            raise SurrogateError(f"factor {clash[0]!r} has the name of a limit_grid column "
                                 f"({', '.join(_GRID_COLUMNS)}); use limit(..., at=...).to_frame()")
        unknown = [k for k in ranges_or_values if k not in others]
        if unknown:
            raise SurrogateError(f"unknown factor {unknown[0]!r} for the grid; other factors are {others}")
        axes = []
        for f in others:
            v = ranges_or_values.get(f)
            if v is None:
                v = np.linspace(*self.coding[f], int(levels))
            try:
                v = np.atleast_1d(np.asarray(v, dtype=float)).ravel()
            except (TypeError, ValueError):
                raise SurrogateError(f"grid values of {f!r} must be numbers, got {v!r}") from None
            axes.append(v)
        mesh = np.meshgrid(*axes, indexing="ij") if axes else []
        fixed = {f: m.ravel() for f, m in zip(others, mesh)}
        nominal = self.limit(solve, t, side=side, at=fixed)
        out = pd.DataFrame(fixed)
        out["limit"] = np.asarray(nominal.value, dtype=float).ravel()
        out["predicted"] = np.asarray(nominal.predicted, dtype=float).ravel()
        out["status"] = np.asarray(nominal.status, dtype=object).ravel()
        if confidence is not None:
            cons = self.limit(solve, t, side=side, confidence=confidence, at=fixed)
            out["limit_conservative"] = np.asarray(cons.value, dtype=float).ravel()
            out["bound"] = np.asarray(cons.bound, dtype=float).ravel()
            out["status_conservative"] = np.asarray(cons.status, dtype=object).ravel()
        else:
            out["limit_conservative"] = np.nan
            out["bound"] = np.nan
            out["status_conservative"] = None
        out.attrs.update(solve=solve, target=t, side=side, confidence=confidence,
                         units={**{f: self.units[f] for f in others}, "limit": self.units[solve],
                                "limit_conservative": self.units[solve],
                                "predicted": self.response_unit, "bound": self.response_unit})
        if units:
            from surrogate._display import with_units

            return with_units(out)
        return out

    # ------------------------------------------------ generic inversion hooks
    def _free_function(self, k: int, coded: list[np.ndarray], t, level, screen: bool = False):
        """``h(u, sl)``: prediction (or bound) minus target along the free coded factor ``k``.

        ``u`` has shape ``(m,)`` or ``(m, n_grid)`` for the points ``sl`` of the
        flattened broadcast of the fixed factors and the target. With ``screen``
        ``h`` has the sign of the prediction (or, with a ``level``, of the bound)
        minus the target but is that value only where a kind cannot prove its sign
        more cheaply (:meth:`_screened_predict`, :meth:`_screened_values`): for a
        scan, which reads signs only.
        """
        shape = np.broadcast_shapes(coded[0].shape, np.shape(t))
        flat = [np.broadcast_to(c, shape).ravel() for c in coded]
        tf = np.broadcast_to(t, shape).ravel()

        def h(u, sl):
            u = np.asarray(u, dtype=float)
            ex = (slice(None),) + (None,) * (u.ndim - 1)
            cols = [np.broadcast_to(c[sl][ex], u.shape) if i != k else u for i, c in enumerate(flat)]
            X = np.stack([c.ravel() for c in cols], axis=1)
            if screen and level is None:
                cols_ = [X[:, i] for i in range(X.shape[1])]
                y = np.asarray(self._screened_predict(cols_, np.broadcast_to(tf[sl][ex], u.shape).ravel()),
                               dtype=float)
            elif screen:
                y = self._screened_values(X, level, np.broadcast_to(tf[sl][ex], u.shape).ravel())
            else:
                y = self._scan_values(X, level)
            return y.reshape(u.shape) - tf[sl][ex]

        return h, shape, int(np.prod(shape, dtype=int))

    def _scan_values(self, X: np.ndarray, level: float | None) -> np.ndarray:
        """Prediction (``level`` None) or upper one-sided bound at coded rows ``X``."""
        cols = [X[:, i] for i in range(X.shape[1])]
        return self._predict(cols) if level is None else self._bound(cols, level)

    def _screened_values(self, X: np.ndarray, level: float, t: np.ndarray) -> np.ndarray:
        """The upper one-sided bound at rows ``X`` where the prediction is at most ``t``, the prediction elsewhere.

        Either way the value minus ``t`` has the bound's sign: every kind's bound at a
        level of at least 0.5 is the prediction plus a non-negative multiple of a
        standard deviation (the maximum's, the largest of such bounds), so where the
        prediction exceeds the target the bound does too, and the standard deviation,
        the costly part of a GP's bound, is not computed there.
        """
        cols = [X[:, i] for i in range(X.shape[1])]
        y = np.array(self._screened_predict(cols, t), dtype=float)
        need = ~(y > t)  # NaN too: its bound decides
        if need.any():
            y[need] = self._screened_bound([c[need] for c in cols], level, t[need])
        elif len(y):  # a kind that cannot bound (a quadratic without residual freedom) still says so
            self._bound([c[:1] for c in cols], level)
        return y

    def _screened_predict(self, coded, t):
        """Hook: a value with the sign of the prediction minus ``t`` at each row (default: the prediction).

        Where a kind can prove its prediction below ``t`` it may return a cheaper value
        below ``t`` instead (:meth:`surrogate.gp.GaussianProcessSurrogate._screened_predict`);
        it must be the prediction wherever that exceeds ``t``.
        """
        return self._predict(coded)

    def _screened_bound(self, coded, level: float, t):
        """Hook: a value with the sign of the bound minus ``t`` at each row (default: the bound itself).

        A kind whose exact bound is costly may return, where it can prove the bound
        below ``t``, a cheaper upper bound of it that is below ``t`` too
        (:meth:`surrogate.gp.GaussianProcessSurrogate._screened_bound`).
        """
        return self._bound(coded, level)

    def _limit(self, k, coded, t, side, level):
        """Hook: ``value, predicted, code, bound`` (natural units; code into the status tables)."""
        h, shape, n = self._free_function(k, coded, t, level)
        mirror = -1.0 if side == "lower" else 1.0
        scan = None
        if level is None or level >= 0.5:  # the scan reads signs; the root polish, values
            hs = self._free_function(k, coded, t, level, screen=True)[0]
            scan = lambda v, sl: hs(mirror * v, sl)  # noqa: E731
        u, code = inv.first_crossing(lambda v, sl: h(mirror * v, sl), n, method="bracket", scan=scan)
        u = (mirror * u).reshape(shape)
        code = code.reshape(shape)
        value = self._u_to_natural(u, k)
        at = self._at(k, coded, shape, np.where(np.isnan(u), 0.0, u))
        predicted = np.where(np.isnan(u), np.nan, self._predict(at))
        bound = (np.where(np.isnan(u), np.nan, self._bound(at, level)) if level is not None
                 else np.full(shape, np.nan))
        return value, predicted, code, bound

    def _at(self, k, coded, shape, u):
        return [np.broadcast_to(c, shape) if i != k else np.asarray(u) for i, c in enumerate(coded)]

    def _window(self, k, coded, t):
        # the scan and the bisection of every boundary read signs only: a kind's screened
        # prediction (_screened_predict) gives the same intervals
        h, shape, n = self._free_function(k, coded, t, None, screen=True)
        iv, code, count = inv.scan_window(h, n)
        return iv.reshape(shape + iv.shape[1:]), code.reshape(shape), count.reshape(shape)

    def _optimum(self, k, coded):
        h, shape, n = self._free_function(k, coded, np.zeros(()), None)
        u, f, code = inv.scan_minimum(h, n)
        return u.reshape(shape), f.reshape(shape), code.reshape(shape)


def bound_reasons(reasons, level: float):
    """The limit reasons of a conservative limit: they speak of the bound, not the prediction."""
    bound = f"the one-sided {100 * level:g}% upper prediction bound"
    out = np.empty(len(reasons), dtype=object)
    out[:] = [r.replace("the whole range meets the target", f"{bound} meets the target over the whole range")
               .replace("the prediction", bound) for r in reasons]
    return out


def check_level(level, what: str) -> float:
    try:
        lv = float(level)
    except (TypeError, ValueError):
        raise SurrogateError(f"{what} must be a number in (0, 1), got {level!r}") from None
    if not 0.0 < lv < 1.0:
        raise SurrogateError(f"{what} must be in (0, 1), got {level!r}")
    return lv
