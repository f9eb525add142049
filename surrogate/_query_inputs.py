"""How a surrogate reads a question: its inputs checked and broadcast, its defaults, its statuses.

:class:`QueryInputs` is the half of :class:`surrogate._query.QueryFront` that
turns what a user passes (a frame, a mapping, keywords, ``at=``; natural units)
into checked, broadcast arrays and coded values, fills in the surrogate's own
question (solve factor, target, side), and turns an inversion's status codes
into statuses and reasons, marking a point whose fixed factors lie outside the
design region as an extrapolation.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

from surrogate import inversion as inv
from surrogate import results as res
from surrogate._polynomial import to_coded, to_natural
from surrogate._info import SIDES
from surrogate.errors import SurrogateError

# Fixed factors this far outside [-1, 1] (coded) count as extrapolation; less is rounding.
_EXTRAP_TOL = 1e-9


class QueryInputs:
    """Reading a question's inputs (a mixin of :class:`surrogate._query.QueryFront`)."""

    def _values(self, data, kwargs: dict, names: list[str]) -> dict[str, np.ndarray]:
        """Numeric arrays for ``names`` from a DataFrame/mapping or keywords."""
        if data is not None and kwargs:
            raise SurrogateError(
                "give factor values either as a DataFrame or as keywords, not both "
                f"(keywords: {sorted(kwargs)})"
            )
        source = kwargs if data is None else data
        if data is not None and not isinstance(data, (pd.DataFrame, Mapping)):
            source = self._array_columns(data, names)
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
                raise SurrogateError(f"unknown factor {unknown[0]!r}; expected values for {names}")
        missing = [n for n in names if n not in keys]
        if missing:
            raise SurrogateError(f"missing value for factor {missing[0]!r}; expected values for {names}")
        out = {}
        for n in names:
            try:
                out[n] = np.asarray(source[n], dtype=float)
            except (TypeError, ValueError):
                raise SurrogateError(f"factor {n!r} must be numeric, got {source[n]!r}") from None
        return out

    def _array_columns(self, data, names: list[str]) -> dict[str, np.ndarray]:
        """The columns of a 2-D array (n, k) in factor order, as scikit-learn estimators take ``X``."""
        if isinstance(data, (str, bytes)):
            raise SurrogateError(f"factor values must be a DataFrame, a mapping or a 2-D array, got {data!r}")
        try:
            X = np.asarray(data, dtype=float)
        except (TypeError, ValueError):
            raise SurrogateError(
                f"factor values must be a DataFrame, a mapping or a 2-D numeric array, got {type(data).__name__}"
            ) from None
        if X.ndim != 2 or X.shape[1] != len(names):
            raise SurrogateError(
                f"a 2-D array of factor values needs shape (n, {len(names)}), one column per factor in the "
                f"order {names}; got shape {X.shape}")
        return {n: X[:, i] for i, n in enumerate(names)}

    def _coded(self, values: Mapping[str, np.ndarray]) -> list[np.ndarray]:
        arrays = np.broadcast_arrays(*(values[f] for f in self.factors))
        return [to_coded(a, self._low[i], self._high[i]) for i, a in enumerate(arrays)]

    def _question_default(self, what: str, given):
        if given is not None:
            return given
        q = self.question
        stored = None if q is None else getattr(q, what)
        return stored

    def _solve_name(self, name):
        name = self._question_default("solve", name)
        if name is None:
            raise SurrogateError("no factor to solve for: give one (the surrogate stores no question)")
        return name

    def _side(self, side) -> str:
        side = self._question_default("side", side) or "upper"
        if side not in SIDES:
            raise SurrogateError(f"side = {side!r}: allowed 'upper' (largest value) or 'lower' (smallest value)")
        return side

    def _target_value(self, target):
        target = self._question_default("target", target)
        if target is None:
            raise SurrogateError("no target given and the surrogate stores none (fit(..., target=...))")
        try:
            t = np.asarray(target, dtype=float)
        except (TypeError, ValueError):
            raise SurrogateError(f"target must be a number, got {target!r}") from None
        if not np.all(np.isfinite(t)):
            raise SurrogateError(f"target must be finite, got {target!r}")
        return t

    def _merge_at(self, at, fixed: dict) -> dict:
        """Fixed factor values from ``at=`` (any name) and ``**fixed`` (ordinary names)."""
        if at is None:
            return fixed
        if not isinstance(at, Mapping):
            raise SurrogateError(
                f"at must map factor -> value(s), got {type(at).__name__}; a factor named 'at' "
                "goes in at={'at': ...}")
        twice = [k for k in fixed if k in at]
        if twice:
            raise SurrogateError(f"factor {twice[0]!r} is given both in at= and as a keyword")
        return {**dict(at), **fixed}

    def _query(self, name, fixed, shape, scalar, *, target=None, side=None, confidence=None):
        """The :class:`~surrogate.results.Query` a result carries (values broadcast to ``shape``)."""
        others = [f for f in self.factors if f != name]
        if scalar:
            at = {f: float(np.asarray(fixed[f], dtype=float)) for f in others}
            tv = None if target is None else float(target)
        else:
            at = {f: np.broadcast_to(np.asarray(fixed[f], dtype=float), shape) for f in others}
            tv = None if target is None else np.broadcast_to(np.asarray(target, dtype=float), shape)
        return res.Query(name, self.units[name], at, {f: self.units[f] for f in others}, self.response,
                         self.response_unit, tv, side, confidence)

    def _prepare(self, name: str, fixed: dict):
        """Checked, coded, broadcast values of the other factors, the free one at its centre."""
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
