"""What a surrogate knows of itself: its :class:`SurrogateInfo`, the study's :class:`Question`,
the ``created`` stamp, and reading them back from a saved document."""


from __future__ import annotations

import platform
from collections.abc import Mapping
from dataclasses import dataclass, field
from datetime import datetime, timezone
from typing import Any

import numpy as np

from surrogate import _jsonio
from surrogate._version import __version__ as hobm_version
from surrogate.errors import SurrogateError

SIDES = ("upper", "lower")


@dataclass(frozen=True)
class Question:
    """The question a study asks of its surrogate, stored in ``surrogate.json``.

    Attributes
    ----------
    target : float or None
        Response threshold [response unit], e.g. 120 N.
    side : {"upper", "lower"} or None
        ``"upper"``: the largest feasible value of ``solve`` is wanted (an
        acceleration); ``"lower"``: the smallest (a motion time).
    solve : str or None
        The factor solved for.
    response : str or None
        The response the target applies to.
    unit : str or None
        The response's unit.
    tune : str or None
        The factor a window or an optimum is sought over (``[analysis] tune``, a
        friction): ``doe window`` and ``doe optimum`` default to it.
    """

    target: float | None = None
    side: str | None = None
    solve: str | None = None
    response: str | None = None
    unit: str | None = None
    tune: str | None = None

    def to_dict(self) -> dict:
        return {"target": self.target, "side": self.side, "solve": self.solve,
                "response": self.response, "unit": self.unit, "tune": self.tune}


@dataclass(frozen=True)
class SurrogateInfo:
    """What every surrogate kind carries besides its model: names, coding, provenance.

    ``coding`` maps each factor to the ``(low, high)`` natural values coded -1 / +1,
    which is also the design range the inversions search; ``units`` maps factors
    to units (the response's unit is ``response_unit``).
    """

    factors: tuple[str, ...]
    response: str
    response_unit: str
    coding: Mapping[str, tuple[float, float]]
    units: Mapping[str, str]
    response_range: tuple[float, float]
    coding_source: str = "given"
    study_hash: str | None = None
    created: Mapping[str, Any] = field(default_factory=dict)
    question: Question | None = None


def created_stamp(**libraries: str) -> dict:
    """The ``created`` record: UTC time, hobm-doe, library and Python versions."""
    return {
        "utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "by": f"surrogate.fit (hobm-doe {hobm_version})",
        **libraries,
        "numpy": np.__version__,
        "python": platform.python_version(),
    }


def make_question(factors, response, response_unit, question=None, *, target=None, side=None,
                  solve=None) -> Question | None:
    """Checked :class:`Question` from ``question=`` (a Question or mapping) and/or keywords."""
    if question is None and target is None and side is None and solve is None:
        return None
    if isinstance(question, Question):
        q = question.to_dict()
    elif isinstance(question, Mapping):
        q = dict(question)
        unknown = [k for k in q if k not in ("target", "side", "solve", "response", "unit", "units", "tune")]
        if unknown:
            raise SurrogateError(f"question has unknown key {unknown[0]!r}; allowed target, side, "
                                 "solve, response, unit, tune")
        if "units" in q:
            q["unit"] = q.pop("units")
    elif question is None:
        q = {}
    else:
        raise SurrogateError(f"question must be a surrogate.Question or a mapping, got {question!r}")
    for k, v in (("target", target), ("side", side), ("solve", solve)):
        if v is not None:
            q[k] = v
    t = q.get("target")
    if t is not None:
        try:
            t = float(t)
        except (TypeError, ValueError):
            raise SurrogateError(f"question target must be a number, got {t!r}") from None
        if not np.isfinite(t):
            raise SurrogateError(f"question target must be finite, got {t!r}")
    s = q.get("side")
    if s is not None and s not in SIDES:
        raise SurrogateError(f"question side = {s!r}: allowed 'upper' or 'lower'")
    f = q.get("solve")
    if f is not None and f not in factors:
        raise SurrogateError(f"question solve = {f!r} is not a factor; factors are {list(factors)}")
    r = q.get("response") or response
    if r != response:
        raise SurrogateError(f"question response {r!r} is not the fitted response {response!r}")
    unit = q.get("unit")
    tune = q.get("tune")
    if tune is not None and (tune not in factors or tune == f):
        raise SurrogateError(f"question tune = {tune!r} must be a factor other than solve; factors are "
                             f"{list(factors)}")
    return Question(t, s, f, r, response_unit if unit is None else str(unit), tune)


def info_from_document(doc: dict, created_default=None) -> SurrogateInfo:
    """The :class:`SurrogateInfo` of a document (raises KeyError/TypeError/ValueError when invalid)."""
    resp = doc["response"]
    factors = tuple(f["name"] for f in doc["factors"])
    coding = {f["name"]: (float(f["low"]), float(f["high"])) for f in doc["factors"]}
    units = {f["name"]: f.get("unit") or "" for f in doc["factors"]}
    q = doc.get("question")
    question = None
    if q is not None:
        if not isinstance(q, Mapping):
            raise ValueError("question must be an object")
        question = make_question(factors, resp["name"], resp.get("unit") or "", q)
    return SurrogateInfo(
        factors=factors, response=resp["name"], response_unit=resp.get("unit") or "",
        coding=coding, units=units, response_range=tuple(resp["observed_range"]),
        coding_source=(doc.get("coding") or {}).get("source", "given"),
        study_hash=doc.get("study_hash"), created=doc.get("created") or {}, question=question,
    )


def load_validation(doc: dict):
    validation = doc.get("validation")
    if validation:
        validation = {k: _jsonio.nan(v) for k, v in validation.items()}
    return validation
