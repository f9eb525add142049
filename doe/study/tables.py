"""Readers of a study's tables besides ``[analysis]``: factors, limit-check points, constraints,
desirabilities, ``[execution]``, and the size check of the design.

Each takes the parsed TOML and returns validated values, or raises
:class:`~doe.errors.StudyError` naming the file and the key path.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

from doe.designs import DesignSpec, design_runs
from doe.errors import StudyError
from doe.execution import EXECUTORS
from doe.grids import GRID_LEVELS, MAX_GRID_POINTS, grid_points, grid_size
from doe.study.schema import CODED_SUFFIX, DEFAULT_MAX_RUNS, RESERVED_COLUMNS, Execution, Factor
from doe.toml_table import TomlTable as _Table
from doe.toml_table import kind as _kind

_FACTOR_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def array_of_tables(path: Path, name: str, raw: Any) -> list:
    if not isinstance(raw, list):
        raise StudyError(path, name, f"expected an array of tables [[{name}]], found {_kind(raw)} {raw!r}")
    return raw


def _response_of(t: _Table, responses: tuple) -> str:
    r = t.str("response", required=True)
    if r not in responses:
        raise t.error("response", f"found {r!r}; must be one of the [[responses]]: "
                                  f"{', '.join(repr(x) for x in responses)}")
    return r


def read_constraints(path: Path, raw: Any, responses: tuple) -> tuple:
    """``[[constraints]]``: response, op (``<=`` or ``>=``), value (the overlay and the constrained limits)."""
    out = []
    for i, c in enumerate(array_of_tables(path, "constraints", raw)):
        t = _Table(path, f"constraints[{i}]", c, ("response", "op", "value"))
        r = _response_of(t, responses)
        op = t.str("op", required=True)
        if op not in ("<=", ">="):
            raise t.error("op", f"found {op!r}; allowed: '<=', '>='")
        out.append({"response": r, "op": op, "value": t.number("value", required=True)})
    return tuple(out)


def read_desirability(path: Path, raw: Any, responses: tuple) -> tuple:
    """``[[desirability]]``: response, goal, low, high, target (goal "target"), weight, importance."""
    out = []
    seen = set()
    for i, c in enumerate(array_of_tables(path, "desirability", raw)):
        t = _Table(path, f"desirability[{i}]", c,
                   ("response", "goal", "low", "high", "target", "weight", "importance"))
        r = _response_of(t, responses)
        if r in seen:
            raise t.error("response", f"{r!r} has a desirability already; give one per response")
        seen.add(r)
        goal = t.choice("goal", ("maximize", "minimize", "target"), None)
        if goal is None:
            raise t.error("goal", "missing required key; allowed: 'maximize', 'minimize', 'target'")
        low, high = t.number("low", required=True), t.number("high", required=True)
        if not low < high:
            raise t.error("high", f"found low = {low:g}, high = {high:g}; need low < high")
        target = t.number("target", None)
        if goal == "target":
            if target is None or not low < target < high:
                raise t.error("target", f"goal 'target' needs low < target < high, found {target!r}")
        elif target is not None:
            raise t.error("target", f"a target is only for goal 'target', found goal {goal!r}")
        weight, importance = t.number("weight", 1.0), t.number("importance", 1.0)
        for k, v in (("weight", weight), ("importance", importance)):
            if not v > 0:
                raise t.error(k, f"expected a number > 0, found {v:g}")
        out.append({"response": r, "goal": goal, "low": low, "high": high, "target": target,
                    "weight": weight, "importance": importance})
    return tuple(out)


def read_execution(path: Path, raw: Any) -> Execution:
    """``[execution]``; ``backend`` is accepted for ``executor``, not both."""
    ex = _Table(path, "execution", raw, ("workers", "executor", "backend", "scheduler", "batch_size",
                                         "max_runs"))
    if ex.has("executor") and ex.has("backend"):
        raise ex.error("backend", "'backend' is the old name of 'executor'; give only executor")
    key = "backend" if ex.has("backend") else "executor"
    return Execution(
        workers=ex.int("workers", None, minimum=1),
        executor=ex.choice(key, EXECUTORS, "local"),
        scheduler=ex.str("scheduler", None),
        batch_size=ex.int("batch_size", None, minimum=1),
        max_runs=ex.int("max_runs", DEFAULT_MAX_RUNS, minimum=1),
    )


def check_sizes(path: Path, design: DesignSpec, k: int, validation_runs: int, max_runs: int) -> None:
    """Refuse a design or a validation set larger than ``max_runs``, before anything is allocated."""
    n = design_runs(design, k)
    if n is not None and n > max_runs:
        raise StudyError(path, "design", f"{design.type} with {k} factors makes {n:,} runs, more than "
                                         f"[execution] max_runs = {max_runs:,}; use fewer factors, levels, "
                                         "centre points or runs (or raise max_runs)")
    if validation_runs > max_runs:
        raise StudyError(path, "analysis.validation_runs",
                         f"found {validation_runs:,}, more than [execution] max_runs = {max_runs:,} "
                         "(raise max_runs to allow it)")


def get_model(path: Path, model: str):
    from doe.errors import ParameterError
    from sim_backend.registry import get_backend

    try:
        return get_backend(model)
    except ParameterError as exc:
        raise StudyError(path, "study.model", str(exc)) from None


def read_factors(path: Path, top: _Table) -> list[Factor]:
    raw = top.data.get("factors")
    if raw is None:
        raise StudyError(path, "factors", "missing required key: a study needs at least one "
                                          "[[factors]] table")
    if not isinstance(raw, list) or not raw:
        raise StudyError(path, "factors", "expected a non-empty array of tables [[factors]], "
                                          f"found {_kind(raw)} {raw!r}")
    factors: list[Factor] = []
    for i, r in enumerate(raw):
        t = _Table(path, f"factors[{i}]", r, ("name", "units", "low", "high", "parameter", "bounds"))
        name = t.str("name", required=True)
        # fullmatch: a trailing newline is not part of an identifier
        if not _FACTOR_RE.fullmatch(name) or name in RESERVED_COLUMNS:
            raise t.error("name", f"found {name!r}; a factor name is an identifier (letters, "
                                  "digits, '_') and not run_id, status or reason")
        if name.endswith(CODED_SUFFIX):
            raise t.error("name", f"found {name!r}; a factor name may not end in {CODED_SUFFIX!r} "
                                  "(design.csv names each factor's coded column <factor>_coded)")
        if any(f.name == name for f in factors):
            raise t.error("name", f"factor {name!r} is defined twice")
        units = t.str("units", "-")
        low = t.number("low", required=True)
        high = t.number("high", required=True)
        if not low < high:
            raise t.error("high", f"low must be < high, found low = {low:g}, high = {high:g}")
        parameter = t.str("parameter", name)
        if any(f.parameter == parameter for f in factors):
            raise t.error("parameter", f"parameter {parameter!r} is already set by another factor")
        bounds = None
        if t.has("bounds"):
            b = t.data["bounds"]
            if (not isinstance(b, list) or len(b) != 2
                    or any(isinstance(x, bool) or not isinstance(x, (int, float)) for x in b)):
                raise t.error("bounds", f"expected [lo, hi] (two numbers), found {b!r}")
            lo, hi = float(b[0]), float(b[1])
            if not lo < hi:
                raise t.error("bounds", f"expected lo < hi, found {b!r}")
            if not (lo <= low and high <= hi):
                raise t.error("low", f"the range [{low:g}, {high:g}] leaves the declared "
                                     f"bounds [{lo:g}, {hi:g}]")
            bounds = (lo, hi)
        factors.append(Factor(name, units, low, high, parameter, bounds))
    return factors


def read_limit_checks(an: _Table, factors: list[Factor], solve: str | None,
                  name: str = "limit_checks") -> tuple[dict[str, float], ...]:
    if solve is None:
        return ()
    others = [f for f in factors if f.name != solve]
    if not an.has(name):
        # a grid over the other factors' region: the check sees all of it, if it can be held
        n = grid_size(others, GRID_LEVELS)
        if n > MAX_GRID_POINTS:
            raise an.error(name, f"the default grid of {GRID_LEVELS} levels of each of the {len(others)} other "
                                 f"factors has {n:,} points, more than {MAX_GRID_POINTS:,}; list the points "
                                 "to check (an array of points)")
        return grid_points(others, GRID_LEVELS)
    raw = an.data[name]
    names = [f.name for f in others]
    if not isinstance(raw, list):
        raise an.error(name, f"expected an array of points, found {_kind(raw)} {raw!r}")
    points = []
    for i, p in enumerate(raw):
        key = f"{name}[{i}]"
        if isinstance(p, dict):
            if sorted(p) != sorted(names):
                raise an.error(key, f"expected values for exactly {names}, found {p!r}")
            values = [p[n] for n in names]
        elif isinstance(p, list):
            if len(p) != len(names):
                raise an.error(key, f"expected {len(names)} values ({', '.join(names)}), found {p!r}")
            values = p
        else:
            raise an.error(key, f"expected [{', '.join(names)}] or a table, found {p!r}")
        point = {}
        for f, v in zip(others, values):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise an.error(key, f"expected numbers, found {p!r}")
            if not f.low <= v <= f.high:
                raise an.error(key, f"{f.name} = {v:g} lies outside the design region "
                                    f"[{f.low:g}, {f.high:g}]")
            point[f.name] = float(v)
        points.append(point)
    return tuple(points)
