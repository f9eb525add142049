"""What an inversion answers: the limit, window and optimum results, the query they carry, the interval.

Small frozen objects, never a bare number that may silently be an extrapolation:
each holds its value with its status and the reason in words, the query it
answers (for :meth:`~LimitResult.to_frame` and the notebook view), and for a limit
its safe value and verification. Fields hold scalars for one query point and
broadcast arrays for many.
"""

from __future__ import annotations

import math
from dataclasses import InitVar, dataclass, field
from typing import Any, ClassVar

import numpy as np

@dataclass(frozen=True)
class Query:
    """What an inversion was asked: the free factor, the fixed values, the target, the units.

    Carried by every result (``result.query``) so that :meth:`LimitResult.to_frame`
    can give one row per query point with units in the headers.

    Attributes
    ----------
    solve : str
        The factor solved for (``solve_unit`` its unit).
    at : dict of str to float or ndarray
        Values of the other factors, broadcast to the result's shape [natural units].
    units : dict of str to str
        Unit of each factor in ``at``.
    response, response_unit : str
    target : float or ndarray or None
        Response threshold (None for an optimum) [response unit].
    side : str or None
        ``"upper"`` or ``"lower"`` for a limit.
    confidence : float or None
        Level of a conservative limit.
    """

    solve: str
    solve_unit: str
    at: dict
    units: dict
    response: str
    response_unit: str
    target: Any = None
    side: str | None = None
    confidence: float | None = None


class _Tabular:
    """``to_frame`` and ``_repr_html_`` of the results (see :mod:`surrogate._display`).

    ``outcome`` is a constructor argument, not a field: inside the design region it is
    the same text as ``status``, so it is kept once (:func:`_outcome_alias`) and shown
    only where it says something else (an extrapolated point's inner status).
    """

    what: ClassVar[str] = ""

    def __post_init__(self, outcome):
        object.__setattr__(self, "_outcome", outcome)

    def to_frame(self, units: bool = True):
        """One row per query point as a pandas DataFrame.

        Parameters
        ----------
        units : bool
            Column headers with units, ``"limit [m/s^2]"`` (default); plain names
            (``"limit"``) with the units in ``df.attrs["units"]`` otherwise.

        Returns
        -------
        DataFrame
            The other factors' values, then the result's fields (see docs/surrogate.md).
        """
        from surrogate._display import result_frame

        return result_frame(self, units=units)

    def _repr_html_(self) -> str:
        from surrogate._display import result_html

        return result_html(self)


@dataclass(frozen=True)
class LimitResult(_Tabular):
    """Largest (``side="lower"``: smallest) value of one factor whose predicted response meets a target.

    Attributes
    ----------
    value : float or ndarray
        The limit in the factor's natural units; NaN when none is feasible.
    predicted : float or ndarray
        Predicted response at ``value`` (back-transformed) [response unit].
    status : str or ndarray of str
        ``"inside"``, ``"all_feasible"``, ``"high_feasible"`` (``side="lower"``:
        ``"low_feasible"``), ``"none_feasible"`` or ``"extrapolation"``.
    reason : str or ndarray of str
        The status in plain words.
    outcome : str or ndarray of str
        An alias of ``status`` (not a field of its own: not in the repr,
        ``dataclasses.fields`` or ``asdict``), except where a fixed factor lies
        outside its design range: there ``status`` is ``"extrapolation"`` and
        ``outcome`` the status the answer would have inside the region.
    bound : float or ndarray
        With ``confidence``, the upper one-sided prediction bound at ``value``;
        otherwise NaN.
    query : Query or None
        What was asked (free factor, fixed values, target, units); used by
        :meth:`to_frame` and the notebook view.
    safe : float or ndarray
        The safe limit: ``value`` moved towards the feasible end by the margin
        calibrated on every simulator check (:mod:`surrogate.verification`);
        NaN when the surrogate was never checked against the simulator, or the
        question asked is not the one it was checked on (another target, side
        or solve factor).
    verification : str
        ``"verified"`` when the surrogate's answer to this question agrees with
        the simulator to its tolerance at fresh points, else ``"unverified"``.
    verification_note : str
        :func:`surrogate.verification.statement`: what the check found, in one line.
    """

    what: ClassVar[str] = "limit"
    value: Any
    predicted: Any
    status: Any
    reason: Any
    outcome: InitVar[Any]
    bound: Any
    query: Query | None = field(default=None, repr=False, compare=False)
    safe: Any = math.nan
    verification: str = "unverified"
    verification_note: str = ""


@dataclass(frozen=True)
class WindowResult(_Tabular):
    """Interval(s) of one factor where the predicted response meets a target.

    Attributes
    ----------
    intervals : tuple of (low, high) or ndarray of shape (..., 2, 2)
        For scalar inputs a tuple of at most two ``(low, high)`` pairs in natural
        units; for array inputs an array whose last two axes are (interval,
        low/high), NaN where an interval does not exist.
    status : str or ndarray of str
        ``"inside"``, ``"all_feasible"``, ``"none_feasible"`` or ``"extrapolation"``.
    reason : str or ndarray of str
    outcome : str or ndarray of str
        An alias of ``status``, except at extrapolated points (see :class:`LimitResult`).
    n_intervals : int or ndarray of int
        Number of disjoint feasible intervals (0, 1 or 2).
    query : Query or None
        What was asked (free factor, fixed values, target, units); used by
        :meth:`to_frame` and the notebook view.
    """

    what: ClassVar[str] = "window"
    intervals: Any
    status: Any
    reason: Any
    outcome: InitVar[Any]
    n_intervals: Any
    query: Query | None = field(default=None, repr=False, compare=False)


@dataclass(frozen=True)
class OptimumResult(_Tabular):
    """Value of one factor that minimises the predicted response within its range.

    Attributes
    ----------
    value : float or ndarray
        Natural units.
    predicted : float or ndarray
        Predicted response there [response unit].
    status : str or ndarray of str
        ``"inside"`` (vertex), ``"boundary"`` (an end of the range) or ``"extrapolation"``.
    reason : str or ndarray of str
    outcome : str or ndarray of str
        An alias of ``status``, except at extrapolated points (see :class:`LimitResult`).
    query : Query or None
        What was asked (free factor, fixed values, target, units); used by
        :meth:`to_frame` and the notebook view.
    """

    what: ClassVar[str] = "optimum"
    value: Any
    predicted: Any
    status: Any
    reason: Any
    outcome: InitVar[Any]
    query: Query | None = field(default=None, repr=False, compare=False)


class IntervalResult(tuple):
    """What :meth:`~surrogate.base.Surrogate.predict_interval` returns: ``(low, high)`` with names.

    A tuple of two items, so ``low, high = rs.predict_interval(...)`` and
    ``iv[0]``, ``iv[1]`` work as on a plain pair; the names and the point
    prediction are attributes (they are not items: unpacking gives two values).

    Attributes
    ----------
    low, high : float or ndarray
        The interval's ends, shape of :meth:`predict` [response unit].
    predicted : float or ndarray
        The prediction at the same points (the back-transformed mean; for the
        maximum kind the largest component prediction): inside ``[low, high]``,
        not necessarily its middle.
    kind : str
        ``"confidence"`` (the mean) or ``"prediction"`` (a new run).
    level : float
        Two-sided coverage.
    """

    def __new__(cls, low, high, predicted, kind: str, level: float):
        self = super().__new__(cls, (low, high))
        self.__dict__.update(predicted=predicted, kind=kind, level=float(level))
        return self

    @property
    def low(self):
        return self[0]

    @property
    def high(self):
        return self[1]

    def __setattr__(self, name, value):
        raise AttributeError(f"IntervalResult is read-only (cannot set {name!r})")

    def __reduce__(self):
        return (type(self), (self[0], self[1], self.predicted, self.kind, self.level))

    def __repr__(self) -> str:
        return (f"IntervalResult(low={self[0]!r}, high={self[1]!r}, predicted={self.predicted!r}, "
                f"kind={self.kind!r}, level={self.level!r})")

    def _asdict(self) -> dict:
        """``low``, ``high``, ``predicted``, ``kind`` and ``level`` by name (as a NamedTuple's)."""
        return {"low": self[0], "high": self[1], "predicted": self.predicted, "kind": self.kind,
                "level": self.level}


def _outcome_alias(cls):
    """Give a result class its ``outcome`` alias and a repr that shows it only where it differs.

    Set after ``@dataclass``: a class attribute named like the ``outcome`` InitVar
    would become that argument's default.
    """
    def outcome(self):
        return self._outcome

    outcome.__doc__ = ("The status without the extrapolation flag: an alias of ``status`` except where "
                       "a fixed factor lies outside its design range.")
    cls.outcome = property(outcome)
    plain_repr = cls.__repr__

    def __repr__(self):
        text = plain_repr(self)
        if np.any(np.asarray(self.status, dtype=object) != np.asarray(self._outcome, dtype=object)):
            text = text[:-1] + f", outcome={self._outcome!r})"
        return text

    cls.__repr__ = __repr__
    return cls


for _cls in (LimitResult, WindowResult, OptimumResult):
    _outcome_alias(_cls)
