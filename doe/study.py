"""Study files: one TOML loader turning a study into a tree of frozen dataclasses.

A study says which model to run (``[study] model``), which of its parameters
vary (``[[factors]]``) and over which design (``[design]``), which stay fixed
(``[model]``, ``[trajectory]``), what is measured (``[[responses]]``), what to
do with the results (``[analysis]``) and where to run (``[execution]``). Every
key is documented in ``docs/study_files.md`` and ``studies/annotated_example.toml``.

:func:`load_study` is the only way in. It rejects unknown keys, wrong types,
missing required keys and values outside what the model allows, raising
:class:`~doe.errors.StudyError` whose one-line message names the file, the key
path, what was found and what is allowed. It writes nothing anywhere.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
import tomllib
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Mapping

from doe.errors import StudyError
from doe.validate import nearest_names as _suggest

#: default model of a study that names none
DEFAULT_MODEL = "cable_lift_hobm"
#: design types and the options each accepts (besides ``type``)
DESIGN_OPTIONS: dict[str, tuple[str, ...]] = {
    "ccd": ("face", "alpha", "center", "blocks"),
    "box-behnken": ("center",),
    "full-factorial": ("levels",),
    "lhs": ("runs", "seed", "criterion"),
}
CCD_FACES = ("circumscribed", "inscribed", "faced")
CCD_ALPHAS = ("rotatable", "orthogonal")
#: pyDOE3 ``lhs`` criteria (None: plain random Latin hypercube)
LHS_CRITERIA = ("center", "maximin", "centermaximin", "correlation", "lhsmu")
EXECUTION_BACKENDS = ("local", "dask")
#: [analysis] side: the largest ("upper") or smallest ("lower") feasible value of solve
LIMIT_SIDES = ("upper", "lower")
_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]*$")
_FACTOR_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


@dataclass(frozen=True)
class Factor:
    """One factor of the design: a scalar model parameter varied over [low, high].

    Attributes
    ----------
    name : str
        Column name in every table (``design.csv``, ``results.csv``).
    units : str
        SI unit, for documentation and plots (e.g. ``"N*m"``).
    low, high : float
        The design region in natural units: coded -1 and +1.
    parameter : str
        The backend parameter the factor sets (default: ``name``).
    bounds : tuple of 2 float or None
        Hard physical bounds no design point may leave; None means the
        parameter's own domain applies.
    """

    name: str
    units: str
    low: float
    high: float
    parameter: str
    bounds: tuple[float, float] | None = None

    @property
    def center(self) -> float:
        """Natural value at coded 0."""
        return 0.5 * (self.low + self.high)

    @property
    def half_range(self) -> float:
        """Natural distance from coded 0 to coded 1."""
        return 0.5 * (self.high - self.low)


@dataclass(frozen=True)
class DesignSpec:
    """The ``[design]`` table.

    Attributes
    ----------
    type : {"ccd", "box-behnken", "full-factorial", "lhs"}
    face : {"circumscribed", "inscribed", "faced"}
        CCD only.
    alpha : "rotatable", "orthogonal" or float
        CCD only; None means the face's default (rotatable, or 1 for faced).
    center : tuple of 2 int
        Centre points (factorial block, axial block) for a CCD; for
        Box-Behnken only the first is used.
    levels : tuple of int or None
        Full factorial: levels per factor.
    runs : int or None
        LHS: number of points.
    seed : int or None
        LHS: seed (None: the study's seed).
    criterion : str or None
        LHS: pyDOE3 criterion.
    """

    type: str
    face: str = "circumscribed"
    alpha: str | float | None = None
    center: tuple[int, int] = (1, 0)
    levels: tuple[int, ...] | None = None
    runs: int | None = None
    seed: int | None = None
    criterion: str | None = None
    #: CCD: 2 = a factorial block and an axial block, each with its centre points (None: unblocked).
    blocks: int | None = None


@dataclass(frozen=True)
class Analysis:
    """The ``[analysis]`` table: what ``doe run`` does after the simulations.

    Attributes
    ----------
    target : float
        Effort the limits are computed for [N].
    solve : str or None
        Factor solved for in the limit (default ``"acceleration"`` when it is a
        factor, else None: no limit checks).
    response : str
        Response the surrogate is fitted to.
    validation_runs : int
        Size of the seeded LHS validation set inside the design region.
    limit_checks : tuple of dict
        Points of the other factors (factor name -> natural value) where the
        true limit is found on the simulator.
    fit : bool
        Fit, validate and save a surrogate.
    traces : bool
        Write ``traces/<run_id>.csv`` for every design run.
    side : {"upper", "lower"}
        ``"upper"``: the limit is the largest value of ``solve`` whose response
        stays at or below ``target`` (a response rising with it: acceleration,
        mass); ``"lower"``: the smallest (a response falling with it: motion time).
    """

    target: float = 120.0
    solve: str | None = "acceleration"
    response: str = ""
    validation_runs: int = 20
    limit_checks: tuple[Mapping[str, float], ...] = ()
    fit: bool = True
    traces: bool = False
    side: str = "upper"
    #: Model order of the fitted surface: "quadratic", "first-order" or "interaction".
    model: str = "quadratic"


@dataclass(frozen=True)
class Execution:
    """The ``[execution]`` table.

    Attributes
    ----------
    workers : int or None
        Simulation threads (local) or concurrent tasks (dask); None: all cores.
    backend : {"local", "dask"}
    scheduler : str or None
        Address of an existing Dask scheduler (``tcp://host:port``).
    batch_size : int or None
        Runs per committed batch; None: chosen from the worker count.
    """

    workers: int | None = None
    backend: str = "local"
    scheduler: str | None = None
    batch_size: int | None = None


@dataclass(frozen=True)
class Study:
    """A validated study (see the module docstring); build it with :func:`load_study`.

    ``fixed`` is the merged ``[model]`` and ``[trajectory]`` tables
    (parameter name -> value); treat it as read-only.
    """

    path: Path
    name: str
    description: str
    seed: int
    output: Path
    model: str
    factors: tuple[Factor, ...]
    design: DesignSpec
    fixed: dict[str, Any]
    responses: tuple[str, ...]
    analysis: Analysis
    execution: Execution = field(default_factory=Execution)

    @property
    def factor_names(self) -> list[str]:
        """Factor names in study order."""
        return [f.name for f in self.factors]

    def factor(self, name: str) -> Factor:
        """The factor called ``name``."""
        for f in self.factors:
            if f.name == name:
                return f
        raise KeyError(name)

    def to_dict(self) -> dict[str, Any]:
        """Plain, JSON-ready description of the study (for ``study.json`` and hashes)."""
        d = asdict(self)
        d["path"] = str(self.path)
        d["output"] = str(self.output)
        d["limit_checks"] = [dict(p) for p in self.analysis.limit_checks]
        return d

    def hash(self, fingerprint: str = "") -> str:
        """sha256 of everything that shapes the study's results (not where it is written).

        Parameters
        ----------
        fingerprint : str
            The backend's fingerprint of the prepared model, so that a changed
            model source changes the hash too.
        """
        d = self.to_dict()
        for volatile in ("path", "output", "description", "execution"):
            d.pop(volatile)
        _drop_new_defaults(d)
        blob = json.dumps([d, fingerprint], sort_keys=True, default=str)
        return hashlib.sha256(blob.encode()).hexdigest()


#: Model orders of ``[analysis] model`` (surrogate.fit's ``model=``).
MODEL_ORDERS = ("quadratic", "first-order", "interaction")


def _drop_new_defaults(d: dict) -> None:
    """Keys added after studies were first hashed leave the hash alone at their defaults."""
    if d.get("analysis", {}).get("model") == "quadratic":
        d["analysis"].pop("model")
    if d.get("design", {}).get("blocks", "absent") is None:
        d["design"].pop("blocks")


# ---------------------------------------------------------------------------
# the loader


class _Table:
    """A TOML table being read: hands out typed values and remembers used keys."""

    def __init__(self, path: Path, key: str, data: Any, allowed: tuple[str, ...]):
        self.path, self.key = path, key
        if not isinstance(data, dict):
            raise StudyError(path, key, f"expected a table, found {_kind(data)} {data!r}")
        self.data = data
        unknown = [k for k in data if k not in allowed]
        if unknown:
            k = unknown[0]
            raise StudyError(path, self.sub(k), f"unknown key {k!r}; {_suggest(k, allowed)}")

    def sub(self, k: str) -> str:
        return f"{self.key}.{k}" if self.key else k

    def error(self, k: str, message: str) -> StudyError:
        return StudyError(self.path, self.sub(k), message)

    def has(self, k: str) -> bool:
        return k in self.data

    def required(self, k: str) -> Any:
        if k not in self.data:
            raise StudyError(self.path, self.sub(k), "missing required key")
        return self.data[k]

    def str(self, k: str, default: str | None = None, required: bool = False) -> str | None:
        v = self.required(k) if required else self.data.get(k, default)
        if v is not None and not isinstance(v, str):
            raise self.error(k, f"expected a string, found {_kind(v)} {v!r}")
        return v

    def number(self, k: str, default: float | None = None, required: bool = False) -> float | None:
        v = self.required(k) if required else self.data.get(k, default)
        if v is None:
            return None
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise self.error(k, f"expected a finite number, found {_kind(v)} {v!r}")
        return float(v)

    def int(self, k: str, default: int | None = None, minimum: int | None = None) -> int | None:
        v = self.data.get(k, default)
        if v is None:
            return None
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.error(k, f"expected an integer, found {_kind(v)} {v!r}")
        if minimum is not None and v < minimum:
            raise self.error(k, f"expected an integer >= {minimum}, found {v!r}")
        return v

    def bool(self, k: str, default: bool) -> bool:
        v = self.data.get(k, default)
        if not isinstance(v, bool):
            raise self.error(k, f"expected true or false, found {_kind(v)} {v!r}")
        return v

    def choice(self, k: str, choices: tuple[str, ...], default: str | None) -> str | None:
        v = self.str(k, default)
        if v is not None and v not in choices:
            raise self.error(k, f"found {v!r}; allowed: {', '.join(repr(c) for c in choices)}")
        return v


def _kind(v: Any) -> str:
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string",
            list: "an array", dict: "a table"}.get(type(v), type(v).__name__)


def load_study(path, backend=None) -> Study:
    """Read, validate and return the study in ``path``.

    Parameters
    ----------
    path : str or Path
        A TOML study file.
    backend : Backend, optional
        The model to validate against; by default the one named in
        ``[study] model`` is taken from :mod:`sim_backend.registry`.

    Returns
    -------
    Study

    Raises
    ------
    StudyError
        Missing or unreadable file, TOML syntax error, unknown key, wrong type,
        missing required key, or a value the model does not allow. The message
        names the file and the key path.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise StudyError(path, None, "no such study file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise StudyError(path, None, f"cannot read study file ({exc})") from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise StudyError(path, None, f"TOML syntax error: {exc}") from None

    top = _Table(path, "", raw, ("study", "factors", "design", "model", "trajectory",
                                 "responses", "analysis", "execution"))
    st = _Table(path, "study", top.required("study"),
                ("name", "description", "seed", "output", "model"))
    name = st.str("name", required=True)
    if not _NAME_RE.match(name):
        raise st.error("name", f"found {name!r}; a study name must be folder-safe: letters, "
                               "digits, '.', '_' or '-', starting with a letter or digit")
    description = st.str("description", "")
    seed = st.int("seed", 0, minimum=0)
    output = Path(st.str("output", f"reports/{name}"))
    model = st.str("model", DEFAULT_MODEL)

    factors = _factors(path, top)
    names = [f.name for f in factors]
    design = _design(path, top.data.get("design"), len(factors))
    _warn_duplicate_centres(path, design)

    fixed: dict[str, Any] = {}
    sections: dict[str, str] = {}
    for section in ("model", "trajectory"):
        tbl = top.data.get(section, {})
        if not isinstance(tbl, dict):
            raise StudyError(path, section, f"expected a table, found {_kind(tbl)} {tbl!r}")
        for k, v in tbl.items():
            if k in fixed:
                raise StudyError(path, f"{section}.{k}", f"{k!r} is also set in [{sections[k]}]; "
                                                         "set it once, in the table it belongs to")
            fixed[k] = v
            sections[k] = section

    responses: list[str] = []
    raw_resp = top.data.get("responses", [])
    if not isinstance(raw_resp, list):
        raise StudyError(path, "responses", "expected an array of tables [[responses]], "
                                            f"found {_kind(raw_resp)} {raw_resp!r}")
    for i, r in enumerate(raw_resp):
        rt = _Table(path, f"responses[{i}]", r, ("name",))
        rname = rt.str("name", required=True)
        if rname in responses:
            raise rt.error("name", f"response {rname!r} is listed twice")
        responses.append(rname)

    an = _Table(path, "analysis", top.data.get("analysis", {}),
                ("target", "solve", "response", "validation_runs", "limit_checks", "fit", "traces", "side",
                 "model"))
    target = an.number("target", 120.0)
    solve = an.str("solve", None)
    if solve is None:
        # the default applies when there is such a factor (a friction-only study has none)
        solve = "acceleration" if "acceleration" in names else None
    elif solve not in names:
        raise an.error("solve", f"found {solve!r}; must be one of the factors: "
                                f"{', '.join(repr(n) for n in names)}")
    if solve is None and an.has("limit_checks"):
        raise an.error("limit_checks", "limit checks need [analysis] solve (the factor to "
                                       "solve for); none of the factors is 'acceleration'")
    response = an.str("response", responses[0] if responses else None)
    validation_runs = an.int("validation_runs", 20, minimum=0)
    fit = an.bool("fit", True)
    traces = an.bool("traces", False)
    side = an.choice("side", LIMIT_SIDES, "upper")
    model_order = an.choice("model", MODEL_ORDERS, "quadratic")
    limit_checks = _limit_checks(an, factors, solve)

    ex = _Table(path, "execution", top.data.get("execution", {}),
                ("workers", "backend", "scheduler", "batch_size"))
    execution = Execution(
        workers=ex.int("workers", None, minimum=1),
        backend=ex.choice("backend", EXECUTION_BACKENDS, "local"),
        scheduler=ex.str("scheduler", None),
        batch_size=ex.int("batch_size", None, minimum=1),
    )

    # what only the model can tell: parameter names, domains, sections, responses
    from doe.validate import check_against_backend

    if backend is None:
        backend = _get_backend(path, model)
    response = check_against_backend(path, backend, factors, fixed, sections, responses, response)

    return Study(
        path=path, name=name, description=description, seed=seed, output=output,
        model=model, factors=tuple(factors), design=design, fixed=fixed,
        responses=tuple(responses) or (response,),
        analysis=Analysis(target=target, solve=solve, response=response,
                          validation_runs=validation_runs, limit_checks=limit_checks,
                          fit=fit, traces=traces, side=side, model=model_order),
        execution=execution,
    )


def _get_backend(path: Path, model: str):
    from doe.errors import ParameterError
    from sim_backend.registry import get_backend

    try:
        return get_backend(model)
    except ParameterError as exc:
        raise StudyError(path, "study.model", str(exc)) from None


def _factors(path: Path, top: _Table) -> list[Factor]:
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
        if not _FACTOR_RE.match(name) or name in ("run_id", "status", "reason"):
            raise t.error("name", f"found {name!r}; a factor name is an identifier (letters, "
                                  "digits, '_') and not run_id, status or reason")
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


def _design(path: Path, raw: Any, k: int) -> DesignSpec:
    if raw is None:
        raise StudyError(path, "design", "missing required table [design]")
    if not isinstance(raw, dict):
        raise StudyError(path, "design", f"expected a table, found {_kind(raw)} {raw!r}")
    typ = raw.get("type")
    if typ is None:
        raise StudyError(path, "design.type", "missing required key; allowed: "
                         + ", ".join(repr(t) for t in DESIGN_OPTIONS))
    if typ not in DESIGN_OPTIONS:
        raise StudyError(path, "design.type", f"unknown design type {typ!r}; "
                         + _suggest(str(typ), DESIGN_OPTIONS))
    t = _Table(path, "design", raw, ("type",) + DESIGN_OPTIONS[typ])

    if typ == "ccd":
        if k < 2:
            raise StudyError(path, "factors", f"a CCD needs at least 2 factors, found {k}")
        face = t.choice("face", CCD_FACES, "circumscribed")
        alpha = t.data.get("alpha")
        if alpha is not None:
            if isinstance(alpha, str):
                if alpha not in CCD_ALPHAS:
                    raise t.error("alpha", f"found {alpha!r}; allowed: 'rotatable', "
                                           "'orthogonal' or a number > 0")
            elif isinstance(alpha, bool) or not isinstance(alpha, (int, float)) \
                    or not math.isfinite(alpha) or alpha <= 0:
                raise t.error("alpha", f"found {alpha!r}; allowed: 'rotatable', "
                                       "'orthogonal' or a number > 0")
            else:
                alpha = float(alpha)
            if face == "faced" and alpha != 1.0:
                raise t.error("alpha", f"found {alpha!r}; a face-centred CCD has alpha = 1 "
                                       "(leave alpha out, or use face = 'circumscribed')")
        center = _center(t, pair=True)
        return DesignSpec("ccd", face=face, alpha=alpha, center=center, blocks=_ccd_blocks(t))
    if typ == "box-behnken":
        if k < 3:
            raise StudyError(path, "factors", f"a Box-Behnken design needs at least 3 factors, "
                                              f"found {k}")
        return DesignSpec("box-behnken", center=_center(t, pair=False))
    if typ == "full-factorial":
        lv = t.data.get("levels", 3)
        if isinstance(lv, list):
            if len(lv) != k:
                raise t.error("levels", f"expected one level count per factor ({k}), found {lv!r}")
            levels = lv
        else:
            levels = [lv] * k
        for x in levels:
            if isinstance(x, bool) or not isinstance(x, int) or x < 2:
                raise t.error("levels", f"expected an integer >= 2 (or a list of them), found {lv!r}")
        return DesignSpec("full-factorial", levels=tuple(levels))
    # lhs
    runs = t.int("runs", None, minimum=2)
    if runs is None:
        raise t.error("runs", "missing required key for an LHS design")
    seed = t.int("seed", None, minimum=0)
    criterion = t.choice("criterion", LHS_CRITERIA, None)
    return DesignSpec("lhs", runs=runs, seed=seed, criterion=criterion)


class StudyWarning(UserWarning):
    """A legal study whose design wastes or double-counts runs."""


def _warn_duplicate_centres(path: Path, design: DesignSpec) -> None:
    """Warn when centre points repeat one deterministic run (the simulators here are deterministic)."""
    if design.type not in ("ccd", "box-behnken"):
        return
    n = sum(design.center)
    per_block = design.center if design.blocks else (n,)
    if max(per_block) > 1 or (not design.blocks and n > 1):
        import warnings

        warnings.warn(
            f"{path}: [design] center gives {n} centre runs; a deterministic simulation repeats "
            "itself exactly, so the store simulates the centre once and the fit counts identical "
            "runs once (collapse_replicates): they add no pure error", StudyWarning, stacklevel=3)


def _ccd_blocks(t: _Table) -> int | None:
    """``[design] blocks``: 1 (none) or 2 (factorial block + axial block, pyDOE3's two halves)."""
    b = t.int("blocks", None, minimum=1)
    if b is not None and b > 2:
        raise t.error("blocks", f"found {b}; allowed 1 or 2 (the factorial points with the first "
                                "centre count, the axial points with the second)")
    return None if b in (None, 1) else b


def _center(t: _Table, pair: bool) -> tuple[int, int]:
    c = t.data.get("center", 1)
    bad = t.error("center", f"expected an integer >= 0{' or [factorial, axial]' if pair else ''}, "
                            f"found {c!r}")
    if isinstance(c, list) and pair:
        if len(c) != 2 or any(isinstance(x, bool) or not isinstance(x, int) or x < 0 for x in c):
            raise bad
        return (c[0], c[1])
    if isinstance(c, bool) or not isinstance(c, int) or c < 0:
        raise bad
    return (c, 0)


def _limit_checks(an: _Table, factors: list[Factor], solve: str | None
                  ) -> tuple[dict[str, float], ...]:
    if solve is None:
        return ()
    others = [f for f in factors if f.name != solve]
    if not an.has("limit_checks"):
        if not others:
            return ()
        # the centre and two opposite corners of the other factors' region
        return (
            {f.name: f.center for f in others},
            {f.name: f.low for f in others},
            {f.name: f.high for f in others},
        )
    raw = an.data["limit_checks"]
    names = [f.name for f in others]
    if not isinstance(raw, list):
        raise an.error("limit_checks", f"expected an array of points, found {_kind(raw)} {raw!r}")
    points = []
    for i, p in enumerate(raw):
        key = f"limit_checks[{i}]"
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
