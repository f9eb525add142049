"""Several responses at once: overlaid constraints and Derringer–Suich desirability.

>>> import surrogate
>>> cons = [surrogate.multi.Constraint("peak", "<=", 120.0),
...         surrogate.multi.Constraint("horizontal", "<=", 60.0)]          # doctest: +SKIP
>>> ov = surrogate.overlay({"peak": rs1, "horizontal": rs2}, cons,
...                        x="friction", y="acceleration", mass=30.0)       # doctest: +SKIP
>>> ov.feasible          # bool grid: every constraint met                # doctest: +SKIP
>>> surrogate.multi.constrained_limit(surfaces, cons, "acceleration", friction=10, mass=30)  # doctest: +SKIP
>>> surrogate.desirability(surfaces, [surrogate.multi.Desirability("peak", "minimize", 60, 120)])  # doctest: +SKIP

``surfaces`` is a mapping response -> fitted surrogate (or a sequence of
surrogates, keyed by their ``response``); all must share the factors and
their coding.

Constraints
    ``response <= value`` or ``response >= value`` on the prediction. A
    constrained limit of a factor is the *first crossing* of each constraint
    from the range's feasible end (``side="upper"``: from the low end), and the
    combined limit the smallest of them (``"lower"``: the largest), so the
    whole stretch from the feasible end to the limit meets every constraint.
Desirability (Derringer & Suich 1980, J. Qual. Technol. 12, 214)
    Each response's desirability d in [0, 1]: ``maximize`` d = ((y - low) /
    (high - low))^weight between the bounds, 0 below, 1 above; ``minimize`` d =
    ((high - y) / (high - low))^weight, 1 below low, 0 above high; ``target`` d =
    ((y - low) / (target - low))^weight below the target, ((high - y) / (high -
    target))^weight above it, 0 outside [low, high]. The overall desirability
    D = (prod d_i^r_i)^(1 / sum r_i) with r_i the importances, maximised over
    the coded box by a dense start grid and a bounded Powell polish of the best
    starts (deterministic).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from surrogate.errors import SurrogateError

OPERATORS = ("<=", ">=")
GOALS = ("maximize", "minimize", "target")


@dataclass(frozen=True)
class Constraint:
    """``response <op> value`` on the prediction [response unit]."""

    response: str
    op: str
    value: float

    def __post_init__(self):
        if self.op not in OPERATORS:
            raise SurrogateError(f"constraint on {self.response!r}: operator {self.op!r}; allowed '<=' or '>='")
        if not math.isfinite(float(self.value)):
            raise SurrogateError(f"constraint on {self.response!r}: value must be a finite number")

    def margin(self, y):
        """<= 0 where the constraint holds (``y - value`` for ``<=``, ``value - y`` for ``>=``)."""
        y = np.asarray(y, dtype=float)
        return y - self.value if self.op == "<=" else self.value - y

    def __str__(self) -> str:
        return f"{self.response} {self.op} {self.value:g}"


@dataclass(frozen=True)
class Desirability:
    """One response's Derringer–Suich desirability (see the module docstring)."""

    response: str
    goal: str
    low: float
    high: float
    target: float | None = None
    weight: float = 1.0
    importance: float = 1.0

    def __post_init__(self):
        where = f"desirability of {self.response!r}"
        if self.goal not in GOALS:
            raise SurrogateError(f"{where}: goal {self.goal!r}; allowed {', '.join(map(repr, GOALS))}")
        if not (math.isfinite(self.low) and math.isfinite(self.high) and self.low < self.high):
            raise SurrogateError(f"{where}: needs finite low < high, got ({self.low:g}, {self.high:g})")
        if self.goal == "target":
            if self.target is None or not self.low < self.target < self.high:
                raise SurrogateError(f"{where}: goal 'target' needs low < target < high, got target {self.target!r}")
        elif self.target is not None:
            raise SurrogateError(f"{where}: a target is only for goal 'target'")
        if not (self.weight > 0 and self.importance > 0):
            raise SurrogateError(f"{where}: weight and importance must be > 0")

    def __call__(self, y):
        """d(y) in [0, 1]."""
        y = np.asarray(y, dtype=float)
        lo, hi, w = self.low, self.high, self.weight
        if self.goal == "maximize":
            return np.clip((y - lo) / (hi - lo), 0.0, 1.0) ** w
        if self.goal == "minimize":
            return np.clip((hi - y) / (hi - lo), 0.0, 1.0) ** w
        t = self.target
        below = np.clip((y - lo) / (t - lo), 0.0, 1.0) ** w
        above = np.clip((hi - y) / (hi - t), 0.0, 1.0) ** w
        return np.where(y <= t, below, above)


def _surfaces(surfaces) -> dict:
    if isinstance(surfaces, Mapping):
        out = dict(surfaces)
    elif isinstance(surfaces, Sequence):
        out = {rs.response: rs for rs in surfaces}
    else:
        raise SurrogateError("surfaces must map response -> surrogate (or be a list of surrogates)")
    if not out:
        raise SurrogateError("no surrogates given")
    first = next(iter(out.values()))
    for name, rs in out.items():
        if list(rs.factors) != list(first.factors) or dict(rs.coding) != dict(first.coding):
            raise SurrogateError(f"surrogate of {name!r} has other factors or coding than "
                                 f"{first.response!r}'s; all must share them")
    return out


def _need(surf: dict, responses) -> None:
    for r in responses:
        if r not in surf:
            raise SurrogateError(f"no surrogate of response {r!r}; given: {', '.join(map(repr, surf))}")


def _fixed(rs, fixed: dict, free: Sequence[str]) -> dict:
    out = {}
    for f in rs.factors:
        if f in free:
            continue
        if f in fixed:
            out[f] = float(fixed[f])
        else:
            lo, hi = rs.coding[f]
            out[f] = 0.5 * (lo + hi)  # the centre of the range when not given
    unknown = [k for k in fixed if k not in rs.factors]
    if unknown:
        raise SurrogateError(f"unknown factor {unknown[0]!r}; factors are {list(rs.factors)}")
    return out


@dataclass
class Overlay:
    """Constraints over a grid of two factors (the others fixed).

    Attributes
    ----------
    x, y : str
        The two factors; ``xs``, ``ys`` their grid values [natural units].
    fixed : dict
        The other factors' values.
    predictions : dict of str to ndarray, shape (len(ys), len(xs))
        Each constrained response's prediction.
    holds : list of ndarray of bool
        Per constraint (in order): where it holds.
    feasible : ndarray of bool
        Where every constraint holds.
    """

    x: str
    y: str
    xs: np.ndarray
    ys: np.ndarray
    fixed: dict
    constraints: list
    predictions: dict
    holds: list
    feasible: np.ndarray = field(repr=False)

    @property
    def fraction(self) -> float:
        """Share of the grid where every constraint holds."""
        return float(np.mean(self.feasible))


def overlay(surfaces, constraints, x: str, y: str, *, n: int = 101, **fixed) -> Overlay:
    """Predictions and feasibility of every constraint on an ``n`` x ``n`` grid of ``x`` and ``y``.

    Parameters
    ----------
    surfaces : mapping of str to Surrogate, or sequence of Surrogate
    constraints : sequence of Constraint
    x, y : str
        Two factors, each over its coding range.
    n : int
        Grid points per axis.
    **fixed : float
        Values of the other factors (default: the centres of their ranges).
    """
    surf = _surfaces(surfaces)
    cons = [c if isinstance(c, Constraint) else Constraint(*c) for c in constraints]
    _need(surf, [c.response for c in cons])
    rs0 = next(iter(surf.values()))
    for f in (x, y):
        if f not in rs0.factors:
            raise SurrogateError(f"unknown factor {f!r}; factors are {list(rs0.factors)}")
    if x == y:
        raise SurrogateError("x and y must be two different factors")
    others = _fixed(rs0, fixed, (x, y))
    xs = np.linspace(*rs0.coding[x], n)
    ys = np.linspace(*rs0.coding[y], n)
    X, Y = np.meshgrid(xs, ys)
    preds = {r: np.asarray(surf[r].predict(**{x: X, y: Y}, **others), dtype=float).reshape(X.shape)
             for r in dict.fromkeys(c.response for c in cons)}
    holds = [c.margin(preds[c.response]) <= 0.0 for c in cons]
    feasible = np.logical_and.reduce(holds) if holds else np.ones_like(X, dtype=bool)
    return Overlay(x, y, xs, ys, others, cons, preds, holds, feasible)


def _first_crossing(g, lo: float, hi: float, side: str, n: int) -> tuple[float, str]:
    """End of the stretch where ``g <= 0`` from the feasible end, and a status word."""
    vs = np.linspace(lo, hi, n) if side == "upper" else np.linspace(hi, lo, n)
    gv = np.array([g(v) for v in vs])
    if gv[0] > 0:
        return float("nan"), "none_feasible"
    bad = np.flatnonzero(gv > 0)
    if not len(bad):
        return float(vs[-1]), "all_feasible"
    j = int(bad[0])
    a, b = vs[j - 1], vs[j]
    if gv[j - 1] == 0:
        return float(a), "inside"
    from scipy import optimize

    root = optimize.brentq(g, min(a, b), max(a, b), xtol=1e-12 * (hi - lo), rtol=1e-14)
    return float(root), "inside"


def constrained_limit(surfaces, constraints, solve: str, side: str = "upper", *, n: int = 401,
                      **fixed) -> pd.DataFrame:
    """The limit of ``solve`` that honours every constraint, and each constraint's own.

    Each constraint's limit is its first crossing from the feasible end of the
    range (a scan of ``n`` values, then ``brentq``); the combined limit is the
    smallest (``side="upper"``) or largest (``"lower"``) of them, and the
    constraint giving it is the binding one.

    Returns
    -------
    DataFrame
        One row per constraint (``constraint``, ``limit``, ``status``) and a last
        row ``all`` with the combined limit; ``binding`` marks the constraint(s) giving it.
    """
    if side not in ("upper", "lower"):
        raise SurrogateError(f"side must be 'upper' or 'lower', got {side!r}")
    surf = _surfaces(surfaces)
    cons = [c if isinstance(c, Constraint) else Constraint(*c) for c in constraints]
    if not cons:
        raise SurrogateError("no constraints given")
    _need(surf, [c.response for c in cons])
    rs0 = next(iter(surf.values()))
    if solve not in rs0.factors:
        raise SurrogateError(f"unknown factor {solve!r}; factors are {list(rs0.factors)}")
    others = _fixed(rs0, fixed, (solve,))
    lo, hi = rs0.coding[solve]
    rows = []
    for c in cons:
        rs = surf[c.response]

        def g(v, c=c, rs=rs):
            return float(c.margin(rs.predict(**{solve: v}, **others)))

        v, status = _first_crossing(g, lo, hi, side, n)
        rows.append({"constraint": str(c), "limit": v, "status": status})
    lims = np.array([r["limit"] for r in rows])
    if np.isnan(lims).any():
        comb, status = float("nan"), "none_feasible"
    else:
        comb = float(lims.min() if side == "upper" else lims.max())
        status = "all_feasible" if all(r["status"] == "all_feasible" for r in rows) else "inside"
    for r in rows:
        r["binding"] = bool(np.isfinite(comb) and r["limit"] == comb and status != "all_feasible")
    rows.append({"constraint": "all", "limit": comb, "status": status, "binding": False})
    return pd.DataFrame(rows)


@dataclass
class DesirabilityResult:
    """The point of the largest overall desirability.

    Attributes
    ----------
    point : dict
        Factor -> value [natural units] (fixed factors included).
    overall : float
        D at the point.
    individual : dict
        Response -> d.
    predicted : dict
        Response -> prediction [response unit].
    """

    point: dict
    overall: float
    individual: dict
    predicted: dict

    def table(self) -> pd.DataFrame:
        """One row per response: prediction and its desirability."""
        return pd.DataFrame({"response": list(self.predicted), "predicted": list(self.predicted.values()),
                             "desirability": [self.individual[r] for r in self.predicted]})


def overall_desirability(surfaces, specs, **point) -> tuple[np.ndarray, dict, dict]:
    """D (and each d and prediction) at ``point`` (arrays broadcast)."""
    surf = _surfaces(surfaces)
    specs = [s if isinstance(s, Desirability) else Desirability(**s) for s in specs]
    _need(surf, [s.response for s in specs])
    preds = {s.response: np.asarray(surf[s.response].predict(**point), dtype=float) for s in specs}
    ds = {s.response: s(preds[s.response]) for s in specs}
    r = np.array([s.importance for s in specs])
    with np.errstate(divide="ignore"):
        logs = sum(ri * np.log(ds[s.response]) for ri, s in zip(r, specs))
    return np.exp(logs / r.sum()), ds, preds


def desirability(surfaces, specs, *, starts: int | None = None, polish: int = 5, **fixed) -> DesirabilityResult:
    """Maximise the Derringer–Suich overall desirability over the design region.

    Parameters
    ----------
    surfaces : mapping of str to Surrogate, or sequence of Surrogate
    specs : sequence of Desirability (or dicts of its fields)
    starts : int, optional
        Grid values per free factor (default: about 4000 grid points in all, at least 5).
    polish : int
        Best grid points polished by bounded Powell.
    **fixed : float
        Factors held at a value; the others range over their coding range.
    """
    surf = _surfaces(surfaces)
    specs = [s if isinstance(s, Desirability) else Desirability(**s) for s in specs]
    if not specs:
        raise SurrogateError("no desirability specifications given")
    _need(surf, [s.response for s in specs])
    rs0 = next(iter(surf.values()))
    free = [f for f in rs0.factors if f not in fixed]
    held = _fixed(rs0, fixed, free)
    if not free:
        D, ds, ps = overall_desirability(surf, specs, **held)
        return DesirabilityResult(dict(held), float(D), {k: float(v) for k, v in ds.items()},
                                  {k: float(v) for k, v in ps.items()})
    k = len(free)
    m = starts or max(5, int(round(4000 ** (1.0 / k))))
    bounds = [tuple(map(float, rs0.coding[f])) for f in free]
    axes = [np.linspace(lo, hi, m) for lo, hi in bounds]
    grid = np.array(list(itertools.product(*axes)))
    D, _, _ = overall_desirability(surf, specs, **{f: grid[:, i] for i, f in enumerate(free)}, **held)
    order = np.lexsort((np.arange(len(D)), -D))[:polish]  # best first, ties by grid order

    def neg(v):
        return -float(overall_desirability(surf, specs, **{f: v[i] for i, f in enumerate(free)}, **held)[0])

    from scipy import optimize

    best_x, best_d = grid[order[0]], float(D[order[0]])
    for i in order:
        res = optimize.minimize(neg, grid[i], method="Powell", bounds=bounds,
                                options={"xtol": 1e-10, "ftol": 1e-14})
        if -res.fun > best_d:
            best_x, best_d = np.clip(res.x, [b[0] for b in bounds], [b[1] for b in bounds]), -res.fun
    point = {**{f: float(best_x[i]) for i, f in enumerate(free)}, **held}
    point = {f: point[f] for f in rs0.factors}
    D, ds, ps = overall_desirability(surf, specs, **point)
    return DesirabilityResult(point, float(D), {k_: float(v) for k_, v in ds.items()},
                              {k_: float(v) for k_, v in ps.items()})


__all__ = ["Constraint", "Desirability", "Overlay", "DesirabilityResult", "overlay", "constrained_limit",
           "desirability", "overall_desirability", "OPERATORS", "GOALS"]
