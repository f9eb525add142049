"""Checks of a study against the parameters and responses of the model it names.

(Not to be confused with ``ResponseSurface.validate``, which checks a fitted
surrogate against simulations.)

The TOML loader (:mod:`doe.study`) knows the study file's grammar; only the
model knows which parameters exist, in which table they belong, what values
they take and which responses it measures. These checks run inside
:func:`doe.study.load_study`, before anything is written or simulated.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Mapping, Sequence

from doe.errors import StudyError
from doe.toml_table import nearest_names


def _value_problem(param, value: Any) -> str | None:
    """Why ``value`` is not allowed for ``param`` (None when it is)."""
    kind = param.kind
    if param.choices:
        if not isinstance(value, str) or value not in param.choices:
            return f"found {value!r}; allowed: {param.allowed()}"
        return None
    if kind == "text":
        return None if isinstance(value, str) else f"found {value!r}; allowed: a string"
    if kind.startswith("vector"):
        n = int(kind[-1])
        if (not isinstance(value, list) or len(value) != n
                or any(isinstance(x, bool) or not isinstance(x, (int, float))
                       or not math.isfinite(x) for x in value)):
            return f"found {value!r}; allowed: {param.allowed()}"
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not param.contains(value):
        return f"found {value!r}; allowed: {param.allowed()}"
    return None


def check_against_model(
    path: Path,
    model,
    factors: Sequence,
    fixed: Mapping[str, Any],
    sections: Mapping[str, str],
    responses: Sequence[str],
    response: str | None,
) -> str:
    """Check factors, fixed parameters and responses against ``model``.

    Parameters
    ----------
    path : Path
        The study file (for messages).
    model : sim_backend.model.Model
        The simulation model the study names.
    factors : sequence of Factor
    fixed : mapping of str to object
        Merged ``[model]`` and ``[trajectory]`` keys.
    sections : mapping of str to str
        The table each fixed key came from.
    responses : sequence of str
        ``[[responses]]`` names.
    response : str or None
        ``[analysis] response`` (None: the first response).

    Returns
    -------
    str
        The response the analysis uses (``response`` or its default).

    Raises
    ------
    StudyError
        With the key path of the first offending key.
    """
    params = model.parameters
    scalars = [n for n, p in params.items() if p.kind == "scalar" and not p.choices]
    for i, f in enumerate(factors):
        _check_factor(path, model, i, f, params.get(f.parameter), scalars, fixed, sections)
    _check_fixed(path, model, fixed, sections)
    known = list(model.responses)
    _check_combinations(path, model, factors, fixed, sections, responses, response)
    for i, r in enumerate(responses):
        if r not in model.responses:
            raise StudyError(path, f"responses[{i}].name",
                             f"unknown response {r!r} of model {model.name!r}; {nearest_names(r, known)}")
    if response is None:
        response = known[0]
    elif response not in model.responses:
        raise StudyError(path, "analysis.response",
                         f"unknown response {response!r} of model {model.name!r}; "
                         f"{nearest_names(response, known)}")
    return response


def _check_factor(path: Path, model, i: int, f, p, scalars: list[str], fixed: Mapping[str, Any],
                  sections: Mapping[str, str]) -> None:
    """Factor ``i`` against its model parameter ``p``: a scalar one, not fixed too, its range in the domain."""
    if f.name in model.responses:
        # results.csv has one column per factor and per response
        raise StudyError(path, f"factors[{i}].name",
                         f"factor {f.name!r} has the name of a response of model {model.name!r}; "
                         "a factor's column would clash with the response's in results.csv")
    key = f"factors[{i}].parameter" if f.parameter != f.name else f"factors[{i}].name"
    if p is None:
        raise StudyError(path, key, f"unknown model parameter {f.parameter!r} of model "
                                    f"{model.name!r}; {nearest_names(f.parameter, scalars)}")
    if p.kind != "scalar" or p.choices:
        raise StudyError(path, key, f"parameter {f.parameter!r} is {p.kind}, a factor must "
                                    f"set a scalar parameter; allowed: {', '.join(scalars)}")
    for end in ("low", "high"):
        v = getattr(f, end)
        if not p.contains(v):
            raise StudyError(path, f"factors[{i}].{end}",
                             f"{f.name} = {v:g} is outside the physical domain of "
                             f"{f.parameter!r}: allowed {p.allowed()}")
    if f.bounds is not None:
        lo, hi = f.bounds
        # declared bounds may tighten the parameter's domain, never widen it
        if not (p.contains(lo) or (p.low_open and lo == p.low)) or not p.contains(hi):
            raise StudyError(path, f"factors[{i}].bounds",
                             f"bounds [{lo:g}, {hi:g}] leave the domain of {f.parameter!r}: "
                             f"allowed {p.allowed()}")
    if f.parameter in fixed:
        raise StudyError(path, f"{sections[f.parameter]}.{f.parameter}",
                         f"{f.parameter!r} is set by factor {f.name!r}; remove it from "
                         f"[{sections[f.parameter]}]")


def _check_fixed(path: Path, model, fixed: Mapping[str, Any], sections: Mapping[str, str]) -> None:
    """Each fixed key: a parameter of the model, in its own table, with a value in its domain."""
    params = model.parameters
    for k, v in fixed.items():
        section = sections[k]
        p = params.get(k)
        if p is None:
            names = [n for n, q in params.items() if q.section == section]
            raise StudyError(path, f"{section}.{k}", f"unknown {section} parameter {k!r} of model "
                                                     f"{model.name!r}; {nearest_names(k, names)}")
        if p.section != section:
            raise StudyError(path, f"{section}.{k}", f"{k!r} belongs in [{p.section}], "
                                                     f"not [{section}]")
        problem = _value_problem(p, v)
        if problem:
            raise StudyError(path, f"{section}.{k}", problem)


def _check_combinations(path: Path, model, factors: Sequence, fixed: Mapping[str, Any],
                        sections: Mapping[str, str], responses: Sequence[str], response: str | None) -> None:
    """The model's own verdict on the study's combination of settings (``Model.check_study``)."""
    measured = list(responses) or ([response] if response else list(model.responses)[:1])
    problems = model.check_study(dict(fixed), [f.parameter for f in factors], measured)
    for name, message in problems:
        raise StudyError(path, _key_of(name, factors, fixed, sections, responses), message)


def _key_of(name: str, factors: Sequence, fixed: Mapping[str, Any], sections: Mapping[str, str],
            responses: Sequence[str]) -> str | None:
    """The study key a model's ``check_study`` problem names (a factor, a fixed key or a response)."""
    for i, f in enumerate(factors):
        if f.parameter == name:
            return f"factors[{i}].parameter" if f.parameter != f.name else f"factors[{i}].name"
    if name in fixed:
        return f"{sections[name]}.{name}"
    if name in responses:
        return f"responses[{list(responses).index(name)}].name"
    return None
