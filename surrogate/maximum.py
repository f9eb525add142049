"""Kind ``"maximum"``: the largest of surrogates of smooth component responses.

A model may declare a response as the maximum of component responses it also
reports (the cable lift's ``peak_effort`` is the largest of the peak while
accelerating, the peak while braking and the peak after the stop). Where the
mechanisms trade places the maximum has a ridge, a kink no smooth surrogate can
follow near the target contour; each component is smooth there. This kind fits
one surrogate of ``component_kind`` per component and predicts their maximum,
so the ridge is exactly where the component predictions cross.

Uncertainty is interval arithmetic on the components: if every component lies
in its interval, their maximum lies between the largest lower and the largest
upper end. Each component's interval is taken at the Bonferroni level
``1 - (1 - level) / m`` for ``m`` components, so the maximum's interval (and the
one-sided bound behind ``confidence=``) covers at least ``level`` whatever the
components' dependence. ``predict_std`` is the standard deviation of the
component that attains the maximum.

Inversion (``limit``, ``window``, ``optimum``) is the robust scan plus bisection
every kind without a closed form inherits. The file holds each component's own
document (its kind's format), so a loaded surrogate predicts bit for bit the same.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Mapping, Sequence
from typing import ClassVar

import numpy as np
import pandas as pd

from surrogate import _schema
from surrogate._data import TrainingData, training_data
from surrogate.base import (KindSpec, Question, Surrogate, SurrogateInfo, info_from_document,
                            load_validation)
from surrogate.errors import SurrogateError
from surrogate.surface import ADEQUACY_THRESHOLDS, CODING_RULE
from surrogate.units import display_unit

#: relative tolerance of the check that the response is the maximum of its components
MAX_CHECK_RTOL = 1e-9

#: Options of the maximum kind: name -> (default, description).
OPTIONS = {
    "components": (None, "columns of the component responses whose maximum the response is "
                         "(required; at least two)"),
    "component_kind": ("gp", "kind of the surrogate fitted to each component"),
    "component_options": (None, "options of the component kind, one mapping for all components, "
                                "or a mapping component -> options"),
}


#: a prediction, bound or screened scan whose rows times the components' training runs reach this
#: evaluates the components at the same time, one thread each (at most one per core): their kernels,
#: exponentials and triangular solves run outside the GIL, and each component computes exactly what
#: it computes alone, so the numbers are the same bits (benchmarks/README.md); smaller calls are
#: cheaper in one thread
PARALLEL_WORK = 2 ** 18

_POOL: list = []  # [(pid, executor)]: made on first use, and anew in a forked child


def _threads():
    """The components' thread pool of this process (None on one core)."""
    import os

    try:
        n = len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        n = os.cpu_count() or 1
    if n < 2:
        return None
    if not _POOL or _POOL[0][0] != os.getpid():  # a forked child has the pool but not its threads
        from concurrent.futures import ThreadPoolExecutor

        _POOL[:] = [(os.getpid(), ThreadPoolExecutor(max_workers=min(n, 4), thread_name_prefix="maximum"))]
    return _POOL[0][1]


#: the kind registry and ``surrogate.fit``, bound by :mod:`surrogate.kinds` (which imports this
#: module: importing them here would be a circle)
_REGISTRY: dict = {}
_FIT: list = []


def bind(registry: Mapping, fit) -> None:
    """Give this kind the registry its components come from and the ``fit`` that fits them."""
    _REGISTRY.clear()
    _REGISTRY.update(registry)
    _FIT[:] = [fit]


def check_options(components=None, component_kind="gp", component_options=None) -> None:
    KINDS = _REGISTRY
    if (isinstance(components, str) or not isinstance(components, Sequence) or len(components) < 2
            or not all(isinstance(c, str) for c in components)):
        raise SurrogateError(f"components must list at least two response columns, got {components!r}")
    if len(set(components)) != len(components):
        raise SurrogateError(f"components must be distinct, got {list(components)}")
    if component_kind == MaximumSurrogate.kind or component_kind not in KINDS:
        allowed = ", ".join(k for k in KINDS if k != MaximumSurrogate.kind)
        raise SurrogateError(f"component_kind {component_kind!r} is unknown; allowed: {allowed}")
    if component_options is not None and not isinstance(component_options, Mapping):
        raise SurrogateError(f"component_options must be a mapping, got {component_options!r}")


def _options_of(component_options, component: str, components) -> dict:
    """The options of one component: a per-component mapping, or one mapping for all."""
    if not component_options:
        return {}
    if set(component_options) <= set(components):
        return dict(component_options.get(component) or {})
    return dict(component_options)


def fit_maximum(td: TrainingData, *, data: pd.DataFrame, components: Sequence[str],
                component_kind: str = "gp", component_options=None,
                study_hash: str | None = None, question: Question | None = None) -> "MaximumSurrogate":
    """Fit the maximum kind (see the module docstring); ``surrogate.fit(..., kind="maximum")`` calls it.

    The components are fitted on the rows where the factors, the response and
    every component are complete, with the response's coding and units; the
    response must equal the largest component on those rows (to a relative
    ``MAX_CHECK_RTOL``), or the declaration is wrong and the fit is refused.
    """
    fit_kind = _FIT[0]
    check_options(components, component_kind, component_options)
    components = list(components)
    factors, response = list(td.factors), td.response
    clash = [c for c in components if c in factors or c == response]
    if clash:
        raise SurrogateError(f"component {clash[0]!r} is a factor or the response itself")
    missing = [c for c in components if c not in data.columns]
    if missing:
        raise SurrogateError(f"component column {missing[0]!r} not in the data; columns are {list(data.columns)}")
    cols = factors + [response] + components
    num = data[cols].apply(pd.to_numeric, errors="coerce")
    keep = num.notna().all(axis=1)
    rows = data[keep]
    n_dropped = int((~keep).sum())
    if not len(rows):
        raise SurrogateError("no rows with the response and every component to fit")
    comp = num.loc[keep, components].to_numpy(dtype=float)
    y = num.loc[keep, response].to_numpy(dtype=float)
    top = comp.max(axis=1)
    off = np.abs(y - top) > MAX_CHECK_RTOL * np.maximum(np.abs(y), 1.0)
    if off.any():
        i = int(np.flatnonzero(off)[0])
        raise SurrogateError(
            f"{response!r} is not the largest of {components} (row {rows.index[i]!r}: {y[i]:.9g} vs "
            f"{top[i]:.9g}); the maximum kind needs a response that is exactly their maximum")
    coding = dict(td.coding)
    units = {f: td.units.get(f, "") for f in factors}
    parts = []
    for c in components:
        q = None if question is None else Question(question.target, question.side, question.solve, c,
                                                    td.response_unit, question.tune)
        parts.append(fit_kind(rows, factors, c, kind=component_kind, coding=coding, units=units,
                              response_unit=td.response_unit, study_hash=study_hash, question=q,
                              **_options_of(component_options, c, components)))
    sub = training_data(rows, factors, response, coding=coding, units=units,
                        response_unit=td.response_unit)
    sub = dataclasses.replace(sub, coding_source=td.coding_source)
    created = dict(parts[0].created)
    info = sub.info(created=created, study_hash=study_hash, question=question)
    rs = MaximumSurrogate(info, component_kind, parts)
    rs.stats = rs._statistics(sub, n_dropped)
    return rs


class MaximumSurrogate(Surrogate):
    """The largest of component surrogates (kind ``"maximum"``; see the module docstring).

    Attributes
    ----------
    component_kind : str
    components : list of Surrogate
        One fitted surrogate per component response, in the order given.
    stats : dict
        n, n_dropped, the components' names and kinds, how often each attains the
        maximum on the training runs, and each component's leave-one-out
        predicted R² where its kind gives one.
    """

    kind: ClassVar[str] = "maximum"
    html_statistics: ClassVar[tuple] = (("pred_r2_min", "smallest component predicted R²", ""),)

    def __init__(self, info: SurrogateInfo, component_kind: str, components: Sequence[Surrogate], *,
                 validation: dict | None = None, limit_check: list | None = None,
                 stats: dict | None = None):
        super().__init__(info, validation=validation, limit_check=limit_check)
        if len(components) < 2:
            raise SurrogateError("a maximum surrogate needs at least two components")
        for c in components:
            if list(c.factors) != self.factors:
                raise SurrogateError(f"component {c.response!r} has factors {c.factors}, not {self.factors}")
            if c.coding != self.coding:
                raise SurrogateError(f"component {c.response!r} is coded differently from the response")
        self.component_kind = component_kind
        self.components = list(components)
        self.stats = dict(stats or {})
        sup = [c.supports for c in self.components]
        # an instance attribute: what the components can do, this one can
        self.supports = {"std": all(s.get("std") for s in sup),
                         "interval": all(s.get("interval") for s in sup), "closed_form": False}

    def __repr__(self) -> str:
        names = [c.response for c in self.components]
        return (f"MaximumSurrogate(response={self.response!r}, components={names!r}, "
                f"component_kind={self.component_kind!r})")

    def refit_options(self, optimize: bool = True) -> dict:
        """The components' own :meth:`~surrogate.base.Surrogate.refit_options`, per component."""
        return {"components": self.component_names, "component_kind": self.component_kind,
                "component_options": {c.response: c.refit_options(optimize) for c in self.components}}

    @property
    def component_names(self) -> list[str]:
        return [c.response for c in self.components]

    # ------------------------------------------------------------- hooks
    def _each(self, fn, coded) -> list:
        """``fn(component)`` for every component, in their order: at once on threads for a large call."""
        rows = int(np.prod(np.broadcast_shapes(*(np.shape(x) for x in coded)), dtype=np.int64))
        runs = max(int(getattr(c, "stats", {}).get("n") or 0) for c in self.components)
        pool = _threads() if rows * runs >= PARALLEL_WORK and len(self.components) > 1 else None
        if pool is None:
            return [fn(c) for c in self.components]
        return list(pool.map(fn, self.components))

    def _stack(self, coded) -> np.ndarray:
        shape = np.broadcast_shapes(*(np.shape(x) for x in coded))
        return np.stack([np.broadcast_to(v, shape) for v in self._each(lambda c: c._predict(coded), coded)])

    def _predict(self, coded):
        return self._stack(coded).max(axis=0)

    def _predict_std(self, coded):
        means = self._stack(coded)
        stds = np.stack([np.broadcast_to(c._predict_std(coded), means.shape[1:]) for c in self.components])
        return np.take_along_axis(stds, means.argmax(axis=0)[None], axis=0)[0]

    def evaluable(self, levels, component_level=None) -> dict | None:
        """Each component's description, its quantiles at the Bonferroni level (None if any has none)."""
        parts = [c.evaluable(levels, self._component_level) for c in self.components]
        if any(p is None for p in parts):
            return None
        return {"type": "maximum", "parts": parts}

    def _component_level(self, level: float) -> float:
        return 1.0 - (1.0 - float(level)) / len(self.components)

    def _interval(self, coded, kind, level):
        lv = self._component_level(level)
        ends = [c._interval(coded, kind, lv) for c in self.components]
        lo = np.max(np.stack([np.broadcast_to(e[0], np.shape(ends[0][1])) for e in ends]), axis=0)
        hi = np.max(np.stack([np.asarray(e[1]) for e in ends]), axis=0)
        return lo, hi

    def _bound(self, coded, level):
        lv = self._component_level(level)
        return np.max(np.stack([np.asarray(b) for b in self._each(lambda c: c._bound(coded, lv), coded)]), axis=0)

    def _screened_bound(self, coded, level, t):
        # the largest of values with each component's bound's sign against t has the sign of the
        # largest bound: below t exactly where every component's bound is
        lv = self._component_level(level)
        return functools.reduce(np.maximum, self._each(lambda c: c._screened_bound(coded, lv, t), coded))

    def _screened_predict(self, coded, t):
        # likewise for the prediction: a component whose mean stays below the target (its own
        # screened prediction says so, e.g. a GP's ceiling) costs nothing there
        return functools.reduce(np.maximum, self._each(lambda c: c._screened_predict(coded, t), coded))

    # -------------------------------------------------------- statistics
    def _statistics(self, td: TrainingData, n_dropped: int) -> dict:
        cols = [td.coded[:, i] for i in range(td.coded.shape[1])]
        means = self._stack(cols)
        wins = np.bincount(means.argmax(axis=0), minlength=len(self.components))
        r2 = [c.stats.get("pred_r2") if hasattr(c, "stats") else None for c in self.components]
        finite = [v for v in r2 if v is not None and np.isfinite(v)]
        return {
            "n": int(len(td.y)),
            "n_dropped": int(n_dropped),
            "components": self.component_names,
            "component_kind": self.component_kind,
            "largest_on_training_runs": {c: int(w) for c, w in zip(self.component_names, wins)},
            "component_pred_r2": {c: v for c, v in zip(self.component_names, r2)},
            "pred_r2_min": float(min(finite)) if finite else float("nan"),
        }

    @property
    def fit_adequacy(self) -> str:
        """Plain-language verdict: every component's own verdict, then the validation of the maximum."""
        problems = []
        for c in self.components:
            verdict = c.fit_adequacy
            if verdict.startswith("NOT adequate"):
                problems.append(f"component {c.response}: {verdict.removeprefix('NOT adequate: ')}")
        problems += self._validation_problems(ADEQUACY_THRESHOLDS)
        if problems:
            return "NOT adequate: " + "; ".join(problems)
        v = self.validation
        pr2 = self.stats.get("pred_r2_min")
        base = f"every component adequate (smallest predicted R² = {pr2:.3f})"
        if not v:
            return f"adequate: {base}; the maximum not yet checked on held-out runs"
        return (f"adequate: validation RMSE {v['rmse_pct_of_range']:.1f}% and largest error "
                f"{v['max_abs_error_pct_of_range']:.1f}% of the response range on {v['n']} held-out runs; "
                f"{base}")

    # ---------------------------------------------------------- text and file
    def _summary(self) -> str:
        u = f" [{display_unit(self.response_unit)}]" if self.response_unit else ""
        s = self.stats
        wins = s.get("largest_on_training_runs") or {}
        out = [f"Maximum surrogate for {self.response}{u} in {', '.join(self.factors)}: the largest of "
               f"{len(self.components)} {self.component_kind} surrogates",
               f"Training runs: {s.get('n')} ({s.get('n_dropped', 0)} dropped)"]
        for c in self.components:
            out.append(f"  {c.response}: largest on {wins.get(c.response, 0)} training runs")
        out += self._validation_lines(u)
        out.append(f"Verdict: {self.adequacy}")
        if self.adequacy != self.fit_adequacy:
            out.append(f"Fit diagnostics: {self.fit_adequacy}")
        out.append("")
        for c in self.components:
            out.append(f"--- component {c.response} ---")
            out.append(c.summary().rstrip("\n"))
        return "\n".join(out) + "\n"

    def _document(self) -> dict:
        doc = self._plain_doc(CODING_RULE)
        doc.update({
            "component_kind": self.component_kind,
            "components": [c._document() for c in self.components],
            "statistics": self.stats,
        })
        doc.update(self._trailer())
        return doc

    @classmethod
    def _from_document(cls, doc: dict) -> "MaximumSurrogate":
        KINDS = _REGISTRY
        factors, _ = _schema.check_common(doc)
        kind = doc.get("component_kind")
        if kind == cls.kind or kind not in KINDS:
            raise SurrogateError(f"component_kind {kind!r} is unknown")
        parts = doc.get("components")
        if not isinstance(parts, list) or len(parts) < 2:
            raise SurrogateError("components must list at least two component surrogates")
        comps = []
        for i, p in enumerate(parts):
            if not isinstance(p, dict) or p.get("kind", "quadratic") != kind:
                raise SurrogateError(f"components[{i}] must be a {kind} surrogate document")
            try:
                comps.append(KINDS[kind].cls._from_document(p))
            except SurrogateError as exc:
                raise SurrogateError(f"components[{i}]: {exc}") from None
        info = info_from_document(doc)
        stats = _check_statistics(doc, [c.response for c in comps])
        return cls(info, kind, comps, validation=load_validation(doc), limit_check=doc.get("limit_check"),
                   stats=stats)


def _check_statistics(doc: dict, names: list[str]) -> dict:
    """The document's ``statistics`` (what :meth:`MaximumSurrogate._statistics` writes), checked.

    The summary and the verdict read ``n``, ``n_dropped``, ``pred_r2_min`` and
    how often each component is the largest, so each must be of its type (a
    one-line error naming the field otherwise); ``pred_r2_min`` may be null (NaN).
    """
    p = "statistics"
    st = dict(_schema.obj(_schema.key(doc, p, ""), p))
    _schema.integer(_schema.key(st, "n", p), f"{p}.n")
    if "n_dropped" in st:
        _schema.integer(st["n_dropped"], f"{p}.n_dropped")
    st["pred_r2_min"] = _schema.number(_schema.key(st, "pred_r2_min", p), f"{p}.pred_r2_min",
                                       finite=False, nullable=True)
    for field, kind in (("largest_on_training_runs", "integer"), ("component_pred_r2", "number")):
        if field not in st:
            continue
        sub = _schema.obj(st[field], f"{p}.{field}")
        for name, v in sub.items():
            if name not in names:
                _schema._fail(f"{p}.{field}", f"names {name!r}, which is not a component "
                              f"({', '.join(map(repr, names))})")
            if kind == "integer":
                _schema.integer(v, f"{p}.{field}.{name}")
            else:
                _schema.number(v, f"{p}.{field}.{name}", finite=False, nullable=True)
    return st


#: The registry entry of this kind (see :data:`surrogate.kinds.KINDS`).
KIND = KindSpec(MaximumSurrogate, fit_maximum, OPTIONS, check_options, needs_table=True)

__all__ = ["MaximumSurrogate", "fit_maximum", "KIND", "OPTIONS"]
