"""The surrogate contract every kind implements (SMT style: public methods check, hooks compute).

A surrogate kind is one module with a subclass of :class:`Surrogate` and a line in
:data:`surrogate.kinds.KINDS` (a :class:`KindSpec`). :class:`Surrogate` holds what
every kind shares (its :class:`~surrogate._info.SurrogateInfo`, ``supports``, the
out-of-sample :meth:`~Surrogate.validate`, :meth:`~Surrogate.summary`,
:meth:`~Surrogate.save` and :meth:`~Surrogate.to_json`) and declares the hooks a kind
implements (``_predict``, ``_predict_std``, ``_interval``, ``_bound``, ``_summary``,
``_document``; ``_limit``, ``_window``, ``_optimum`` for closed forms). The query
methods (predict, limit, window, optimum, ...) are its
:class:`~surrogate._query.QueryFront`; what a kind can do is declared in ``supports``.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import pandas as pd

from surrogate import _jsonio
from surrogate import verification
from surrogate.errors import SurrogateError
from surrogate._info import (SIDES, Question, SurrogateInfo, created_stamp, info_from_document, load_validation,
                             make_question)
from surrogate._query import GRID_LEVELS, QueryFront, bound_reasons, check_level

class Surrogate(QueryFront):
    """Base of every surrogate kind: checked public methods over private hooks.

    Subclasses set ``kind`` (the registry name), ``supports`` (capabilities) and
    implement ``_predict`` and ``_document``; ``_predict_std``/``_bound``/
    ``_interval`` when they give uncertainty, and may override ``_limit``,
    ``_window`` and ``_optimum`` with closed forms.

    Attributes
    ----------
    factors : list of str
    response : str
    response_unit : str
    coding : dict of str to (float, float)
        The design range of each factor (coded -1 / +1).
    units : dict of str to str
        Factor -> unit, and the response's name -> ``response_unit``.
    response_range : (float, float)
        Smallest and largest fitted response [response unit].
    question : Question or None
        The study's question (target, side, solve factor); the defaults of
        :meth:`limit`, :meth:`window` and :meth:`optimum`.
    validation : dict or None
        Out-of-sample check, see :meth:`validate`.
    limit_check : list or None
        Set by the DOE engine (surrogate limit against the simulator's); stored as is.
    """

    kind: ClassVar[str] = ""
    #: Capabilities: ``std`` (predict_std), ``interval`` (predict_interval and
    #: ``confidence=``), ``closed_form`` (exact inversion, no scan).
    supports: ClassVar[dict[str, bool]] = {"std": False, "interval": False, "closed_form": False}

    def __init__(self, info: SurrogateInfo, *, validation: dict | None = None,
                 limit_check: list | None = None):
        self.info = info
        self.factors = list(info.factors)
        self.response = info.response
        self.response_unit = info.response_unit
        self.coding = {f: (float(info.coding[f][0]), float(info.coding[f][1])) for f in self.factors}
        self.units = {f: str(info.units.get(f, "") or "") for f in self.factors}
        self.units[self.response] = self.response_unit
        self.response_range = (float(info.response_range[0]), float(info.response_range[1]))
        self.coding_source = info.coding_source
        self.study_hash = info.study_hash
        self.created = dict(info.created or {})
        self.question = info.question
        self.validation = validation
        self.limit_check = limit_check
        #: the simulator's verdict on this surrogate's limit (:mod:`surrogate.verification`);
        #: set by the DOE engine, stored in ``surrogate.json``; None: never checked
        self.verification: dict | None = None
        self._low = np.array([self.coding[f][0] for f in self.factors])
        self._high = np.array([self.coding[f][1] for f in self.factors])

    @property
    def fit_adequacy(self) -> str:
        """The fit's own diagnostics in one line (R², predicted R², held-out validation)."""
        return "no fit diagnostics for this kind"

    @property
    def adequacy(self) -> str:
        """The verdict on the answer this surrogate gives.

        For a surrogate that answers a limit question (a stored ``solve`` and
        ``target``) it is the simulator's check of that limit
        (:attr:`verification`): adequate only when verified at fresh points. A
        good fit can still put the limit in the wrong place, so R² and predicted
        R² stay diagnostics (:attr:`fit_adequacy`). Without a limit question it
        is :attr:`fit_adequacy`.
        """
        q = self.question
        if q is None or q.solve is None or q.target is None:
            return self.fit_adequacy
        v = self.verification
        if verification.is_verified(v):
            return "adequate: the limit is " + verification.statement(v)
        if v is None:
            return "not verified: the limit was never checked against the simulator"
        return "NOT adequate: the limit is " + verification.statement(v)

    def evaluable(self, levels, component_level=None) -> dict | None:
        """A plain description of the model that a page can evaluate exactly, or None.

        Used by the report's profiler: with it the page computes ``predict``,
        ``predict_interval`` and the prediction bound behind ``confidence=`` from
        the fitted model itself, in the browser. ``levels`` are the two-sided and
        one-sided levels offered; their quantiles are included (at
        ``component_level(level)`` when given: a maximum's components). A kind
        without such a description (the default) is shown from a grid of its
        predictions.
        """
        return None

    def check_support(self, capability: str, what: str) -> None:
        """Refuse, in one line, a method the kind does not declare in ``supports``."""
        if not self.supports.get(capability, False):
            raise SurrogateError(f"a {self.kind} surrogate does not support {what}")

    def refit_options(self, optimize: bool = True) -> dict:
        """Fit options that refit this kind on more runs from this fit's hyperparameters.

        ``optimize=False`` keeps them (the new runs only condition the model: cheap,
        and the accuracy cannot jump with a new optimum); ``True`` starts the
        optimiser from them (a warm start). Sequential refinement alternates the two.
        A kind without hyperparameters (the quadratic) returns ``{}``.
        """
        return {}

    # -------------------------------------------------------------- hooks
    def _predict(self, coded: list[np.ndarray]) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def _predict_std(self, coded):  # pragma: no cover - guarded by supports
        raise NotImplementedError

    def _interval(self, coded, kind, level):  # pragma: no cover - guarded by supports
        raise NotImplementedError

    def _bound(self, coded, level):  # pragma: no cover - guarded by supports
        raise NotImplementedError

    def _summary(self) -> str:  # pragma: no cover - abstract
        raise NotImplementedError

    def _document(self) -> dict:  # pragma: no cover - abstract
        raise NotImplementedError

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
        num = data[cols].apply(pd.to_numeric, errors="coerce").astype(float)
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

    def _validation_lines(self, u: str) -> list[str]:
        """The summary's line of the held-out validation (none before :meth:`validate`); ``u`` the unit suffix."""
        v = self.validation
        if not v:
            return []
        return [f"Validation on {v['n']} held-out runs: RMSE {v['rmse']:.4g}{u} "
                f"({v['rmse_pct_of_range']:.1f}% of range), largest error {v['max_abs_error']:.4g}{u}"]

    def _validation_problems(self, th: Mapping[str, float]) -> list[str]:
        v = self.validation
        problems = []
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
        return problems

    # ---------------------------------------------------------- text and file
    def summary(self) -> str:
        """Plain-text report of the fit (kind-specific layout)."""
        return self._summary()

    def to_dict(self) -> dict:
        """The JSON document (format in ``docs/surrogate.md``) as plain Python objects."""
        return _jsonio.clean(self._document())

    def to_json(self) -> str:
        """The JSON document as text, exactly what :meth:`save` writes."""
        return json.dumps(self.to_dict(), indent=1, allow_nan=False) + "\n"

    def save(self, path) -> None:
        """Write the surrogate as self-describing JSON; :func:`surrogate.load` reads it back."""
        _jsonio.write(self.to_dict(), path)

    # --------------------------------------------- pieces of every document
    def _header(self) -> dict:
        doc = {"format": _jsonio.FORMAT_NAME, "version": _jsonio.FORMAT_VERSION}
        if self.kind != "quadratic":  # a document without a kind is the paper's quadratic (docs/surrogate.md)
            doc["kind"] = self.kind
        doc["created"] = self.created
        doc["study_hash"] = self.study_hash
        if self.question is not None:
            doc["question"] = self.question.to_dict()
        return doc

    def _plain_doc(self, coding_rule: str) -> dict:
        """The header, response, factors and coding every kind without a transform writes."""
        doc = self._header()
        doc.update({
            "response": {"name": self.response, "unit": self.response_unit,
                         "observed_range": list(self.response_range)},
            "factors": self._factors_doc(),
            "coding": {"source": self.coding_source, "rule": coding_rule},
        })
        return doc

    def _factors_doc(self) -> list:
        return [{"name": f, "unit": self.units[f], "low": self.coding[f][0], "high": self.coding[f][1]}
                for f in self.factors]

    def _trailer(self) -> dict:
        return {"validation": self.validation, "limit_check": self.limit_check,
                "verification": self.verification}

    # ------------------------------------------------------------ notebooks
    #: ``(key in stats, label, unit)`` rows of the notebook view; unit ``"response"``
    #: stands for the response's unit. Each kind lists its own.
    html_statistics: ClassVar[tuple] = ()

    def _repr_html_(self) -> str:
        """Notebook view: kind, factors with ranges and units, response, fit statistics,
        adequacy verdict, the stored question and the validation (all text escaped)."""
        from surrogate._display import surrogate_html

        return surrogate_html(self)

__all__ = ["Surrogate", "SurrogateInfo", "Question", "KindSpec", "make_question", "created_stamp",
           "check_level", "bound_reasons", "info_from_document", "load_validation", "SIDES", "GRID_LEVELS"]


@dataclass(frozen=True)
class KindSpec:
    """A registry entry of :data:`surrogate.kinds.KINDS`.

    Attributes
    ----------
    cls : type
        The :class:`Surrogate` subclass; its ``_from_document`` classmethod reads a file.
    fit : callable
        ``fit(training_data, *, study_hash, question, **options) -> cls``.
    options : dict
        Option name -> (default, description), the keywords ``surrogate.fit`` accepts.
    check : callable or None
        ``check(**options)``: raises SurrogateError on a bad option, before the data are read.
    needs_table : bool
        The kind's fit also receives the whole table as ``data=`` (a kind built from
        other columns, such as the maximum of component responses).
    """

    cls: type
    fit: Any
    options: Mapping[str, tuple[Any, str]]
    check: Any = None
    needs_table: bool = False
