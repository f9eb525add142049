"""Study files: one TOML loader turning a study into a tree of frozen dataclasses.

A study says which model to run (``[study] model``), which of its parameters
vary (``[[factors]]``) and over which design (``[design]``), which stay fixed
(``[model]``, ``[trajectory]``), what is measured (``[[responses]]``), what to
do with the results (``[analysis]``) and where to run (``[execution]``). Every
key is documented in ``docs/study_files.md`` and ``studies/annotated_example.toml``.
The ``[design]`` table is handed to the plug-in its ``type`` names
(:mod:`doe.designs`), which validates its own options.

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

from doe.designs import DesignSpec, design_runs, read_design
from doe.errors import StudyError
from doe.grids import GRID_LEVELS, grid_points
from doe.execution import EXECUTORS  # noqa: F401  (re-exported: where the work runs)
from doe.toml_table import TomlTable as _Table
from doe.toml_table import kind as _kind
from sim_backend.registry import DEFAULT_MODEL  # noqa: F401  (the model of a study that names none)

#: most runs a design or a validation set may have unless ``[execution] max_runs`` says otherwise:
#: far beyond any response-surface study, far below what exhausts a machine's memory
DEFAULT_MAX_RUNS = 100_000
#: [analysis] side: the largest ("upper") or smallest ("lower") feasible value of solve
LIMIT_SIDES = ("upper", "lower")
_NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*")
_FACTOR_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
#: columns every results table has besides factors and responses: no factor may take these names
RESERVED_COLUMNS = ("run_id", "status", "reason")
#: design.csv's suffix of a factor's coded column (``friction_coded``): no factor name may end in it
CODED_SUFFIX = "_coded"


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
        The model parameter the factor sets (default: ``name``).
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
class Analysis:
    """The ``[analysis]`` table: what ``doe run`` does after the simulations.

    Attributes
    ----------
    target : float
        Threshold of the response the limits are computed for, in its unit
        (default: the model's ``analysis_defaults.target``).
    solve : str or None
        Factor solved for in the limit (default: the factor setting the model's
        ``analysis_defaults.solve`` parameter, else None: no limit checks).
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
        stays at or below ``target`` (a response rising with it); ``"lower"``:
        the smallest (a response falling with it). Default: the model's side
        when ``solve`` is the model's default, else ``"upper"``.
    tune : str or None
        Factor tuned for the feasible window and the optimum in the report
        (default: the factor setting the model's ``analysis_defaults.tune``
        parameter, else None). It shapes only the report, so it is left out of
        :meth:`Study.hash`.
    model : str
        Model order of the quadratic kind.
    surrogate : str
        Surrogate kind fitted to the design (``surrogate.fit(..., kind=)``):
        ``"quadratic"`` (default, the paper's) or ``"gp"``.
    """

    target: float = math.nan
    solve: str | None = None
    response: str = ""
    validation_runs: int = 20
    limit_checks: tuple[Mapping[str, float], ...] = ()
    fit: bool = True
    traces: bool = False
    side: str = "upper"
    tune: str | None = None
    #: Model order of the fitted surface: "quadratic", "first-order" or "interaction".
    model: str = "quadratic"
    surrogate: str = "quadratic"


@dataclass(frozen=True)
class Refine:
    """The ``[refine]`` table: sequential refinement against the simulator (``doe.refine``).

    Attributes
    ----------
    tolerance : float
        Relative limit error to reach on every grid point (0.01: 1 %).
    budget : int
        New simulations refinement may add to the training runs.
    batch : int
        New simulations per round (simulated in parallel).
    grid : tuple of dict
        Points of the other factors where the limit must hold (checked against
        the simulator's own limit, never trained on).
    grid_levels : tuple of int or None
        Levels per other factor when ``grid`` is a level grid; None for an
        explicit list of points.
    kind : str
        Surrogate kind refined (``surrogate.fit(..., kind=kind)``). Default:
        ``"maximum"`` when the model declares the response the largest of
        components the study records (``Model.maxima``), else ``"gp"``.
    confidence : float
        Level of the conservative limit (``rs.limit(..., confidence=)``).
    components : tuple of str
        For ``kind = "maximum"``: the component responses (recorded responses);
        default: the model's declaration.
    component_kind : str
        For ``kind = "maximum"``: the kind fitted to each component (``"gp"``).
    """

    tolerance: float = 0.01
    budget: int = 200
    batch: int = 8
    grid: tuple[Mapping[str, float], ...] = ()
    grid_levels: tuple[int, ...] | None = None
    kind: str = "quadratic"
    confidence: float = 0.95
    components: tuple[str, ...] = ()
    component_kind: str = "gp"

    def fit_options(self) -> dict:
        """The options ``surrogate.fit`` takes for :attr:`kind` (the maximum's components)."""
        if self.kind != "maximum":
            return {}
        return {"components": list(self.components), "component_kind": self.component_kind}


@dataclass(frozen=True)
class Execution:
    """The ``[execution]`` table.

    Attributes
    ----------
    workers : int or None
        Simulation threads (local) or concurrent tasks (dask); None: all cores.
    executor : {"local", "dask"}
        What runs the simulations: threads of this process, or tasks on a Dask
        cluster (``[execution] executor``; ``backend`` is its old name).
    scheduler : str or None
        Address of an existing Dask scheduler (``tcp://host:port``).
    batch_size : int or None
        Runs per committed batch; None: chosen from the worker count.
    max_runs : int
        Most runs the design, and the validation set, may have
        (:data:`DEFAULT_MAX_RUNS`); a larger one is refused at load time,
        before anything is allocated.
    """

    workers: int | None = None
    executor: str = "local"
    scheduler: str | None = None
    batch_size: int | None = None
    max_runs: int = DEFAULT_MAX_RUNS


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
    refine: Refine | None = None
    #: ``[[constraints]]``: dicts ``response``, ``op`` ("<=" / ">="), ``value`` [response unit]
    constraints: tuple = ()
    #: ``[[desirability]]``: dicts of :class:`surrogate.multi.Desirability`'s fields
    desirability: tuple = ()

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
        d["design"] = self.design.record()
        d["path"] = str(self.path)
        d["output"] = str(self.output)
        d["limit_checks"] = [dict(p) for p in self.analysis.limit_checks]
        d["constraints"] = [dict(c) for c in self.constraints]
        d["desirability"] = [dict(c) for c in self.desirability]
        if self.refine is not None:
            d["refine"]["grid"] = [dict(p) for p in self.refine.grid]
            d["refine"]["components"] = list(self.refine.components)
        return d

    def hash(self, fingerprint: str = "") -> str:
        """sha256 of everything that shapes the study's results (not where it is written).

        The canonical form hashed is :data:`HASH_VERSION` with :meth:`to_dict`
        less what does not shape a result (the paths, the description, the
        execution and ``[analysis] tune``, which only the report reads).

        Parameters
        ----------
        fingerprint : str
            The model's fingerprint of the prepared model, so that a changed
            model source changes the hash too.
        """
        d = self.to_dict()
        for volatile in ("path", "output", "description", "execution"):
            d.pop(volatile)
        d["analysis"].pop("tune")
        blob = json.dumps({"hash_version": HASH_VERSION, "study": d, "fingerprint": fingerprint},
                          sort_keys=True, default=str)
        return hashlib.sha256(blob.encode()).hexdigest()


#: version of the canonical form :meth:`Study.hash` hashes: bump it whenever a change of the
#: schema changes :meth:`Study.to_dict` (a new key, a new default), so that every study hashes anew
HASH_VERSION = 2

#: Model orders of ``[analysis] model`` (surrogate.fit's ``model=``).
MODEL_ORDERS = ("quadratic", "first-order", "interaction")


class StudyWarning(UserWarning):
    """A legal study whose design wastes or double-counts runs."""


def _warn_duplicate_centres(path: Path, design) -> None:
    """Warn when centre points repeat one deterministic run (the simulators here are deterministic)."""
    center = design.options.get("center")
    if center is None:
        return
    center = (center,) if isinstance(center, int) else tuple(center)
    n = sum(center)
    per_block = center if design.options.get("blocks") else (n,)
    if max(per_block) > 1:
        import warnings

        warnings.warn(
            f"{path}: [design] center gives {n} centre runs; a deterministic simulation repeats "
            "itself exactly, so the store simulates the centre once and the fit counts identical "
            "runs once (collapse_replicates): they add no pure error", StudyWarning, stacklevel=3)


# ---------------------------------------------------------------------------
# the loader


def load_study(path, backend=None) -> Study:
    """Read, validate and return a study: a TOML file, a TOML string or a dict.

    Parameters
    ----------
    path : str, Path or dict
        A TOML study file; or the TOML text itself (a string holding a
        newline or a ``[`` table header); or the parsed tables as a dict
        (``{"study": {...}, "factors": [...], ...}``). Messages about a string
        or a dict name ``<string>`` / ``<dict>`` as the file.
    backend : sim_backend.model.Model, optional
        The simulation model to validate against; by default the one named in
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
    if isinstance(path, dict):
        raw, path = path, Path("<dict>")
    else:
        if isinstance(path, str) and ("\n" in path or path.lstrip().startswith("[")):
            text, path = path, Path("<string>")
        else:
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
                                 "responses", "analysis", "execution", "refine", "constraints",
                                 "desirability"))
    st = _Table(path, "study", top.required("study"),
                ("name", "description", "seed", "output", "model"))
    name = st.str("name", required=True)
    if not _NAME_RE.fullmatch(name):
        raise st.error("name", f"found {name!r}; a study name must be folder-safe: letters, "
                               "digits, '.', '_' or '-', starting with a letter or digit")
    description = st.str("description", "")
    seed = st.int("seed", 0, minimum=0)
    output_text = st.str("output", f"reports/{name}")
    if not output_text or any(ord(c) < 32 or ord(c) == 127 for c in output_text):
        raise st.error("output", f"found {output_text!r}; a folder path, without control characters")
    output = Path(output_text)
    model = st.str("model", DEFAULT_MODEL)

    factors = _factors(path, top)
    names = [f.name for f in factors]
    design = read_design(path, top.data.get("design"), len(factors))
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

    # what only the model can tell: parameter names, domains, sections, responses,
    # and the [analysis] defaults it declares (sim_backend.model.AnalysisDefaults)
    if backend is None:
        backend = _get_model(path, model)
    defaults = backend.analysis_defaults
    by_parameter = {f.parameter: f.name for f in factors}

    def default_factor(parameter):
        """The factor setting the model's default parameter, or None (not a factor here)."""
        return by_parameter.get(parameter) if parameter else None

    an = _Table(path, "analysis", top.data.get("analysis", {}),
                ("target", "solve", "response", "validation_runs", "limit_checks", "fit", "traces", "side",
                 "tune", "model", "surrogate"))
    model_target = defaults.target
    if model_target is None and not an.has("target"):
        raise an.error("target", f"missing required key: model {model!r} declares no default target")
    target = an.number("target", model_target)
    solve = an.str("solve", None)
    default_solve = default_factor(defaults.solve)
    if solve is None:
        # the model's default applies when its parameter is a factor of the study
        solve = default_solve
    elif solve not in names:
        raise an.error("solve", f"found {solve!r}; must be one of the factors: "
                                f"{', '.join(repr(n) for n in names)}")
    if solve is None and an.has("limit_checks"):
        raise an.error("limit_checks", "limit checks need [analysis] solve (the factor to "
                                       f"solve for); model {model!r} names no default among the factors")
    model_order = an.choice("model", MODEL_ORDERS, "quadratic")
    surrogate_kind = an.str("surrogate", "quadratic")
    if surrogate_kind != "quadratic":  # "quadratic" is always a kind: only another needs the registry
        # (surrogate.kinds imports statsmodels: ~1 s that a rerun of a finished folder never needs)
        from surrogate.kinds import KINDS as _SURROGATE_KINDS

        surrogate_kind = an.choice("surrogate", tuple(_SURROGATE_KINDS), "quadratic")
    if surrogate_kind != "quadratic" and an.has("model") and model_order != "quadratic":
        raise an.error("model", f"model = {model_order!r} orders a polynomial; it needs "
                                f"surrogate = \"quadratic\", found surrogate = {surrogate_kind!r}")
    tune = an.str("tune", None)
    if tune is None:
        tune = default_factor(defaults.tune)
        tune = None if tune == solve else tune
    elif tune not in names or tune == solve:
        raise an.error("tune", f"found {tune!r}; must be one of the factors other than solve: "
                               f"{', '.join(repr(n) for n in names if n != solve)}")
    response = an.str("response", responses[0] if responses else defaults.response)
    if responses and response not in responses:
        # results.csv holds the listed responses only: the fit would find no column
        raise an.error("response", f"found {response!r}; must be one of the [[responses]]: "
                                   f"{', '.join(repr(r) for r in responses)}")
    validation_runs = an.int("validation_runs", 20, minimum=0)
    fit = an.bool("fit", True)
    traces = an.bool("traces", False)
    # the model's side goes with the model's solve factor; any other limit is "upper" unless set
    side = an.choice("side", LIMIT_SIDES,
                     defaults.side if solve is not None and solve == default_solve
                     else "upper")
    limit_checks = _limit_checks(an, factors, solve)

    execution = _execution(path, top.data.get("execution", {}))
    _check_sizes(path, design, len(factors), validation_runs, execution.max_runs)

    from doe.model_check import check_against_model

    response = check_against_model(path, backend, factors, fixed, sections, responses, response)

    listed = tuple(responses) or (response,)
    if surrogate_kind == "maximum":
        declared = tuple(backend.maxima.get(response, ()))
        if not declared or not all(c in listed for c in declared):
            why = (f"the model declares {response!r} the largest of {', '.join(declared)}: record "
                   f"each as a [[responses]] entry" if declared else
                   f"the model declares no components of {response!r}")
            raise an.error("surrogate", f"surrogate = \"maximum\" needs the components of the "
                                        f"response; {why}")
    constraints = _constraints(path, top.data.get("constraints", []), listed)
    desirability = _desirability(path, top.data.get("desirability", []), listed)
    return Study(
        constraints=constraints, desirability=desirability,
        path=path, name=name, description=description, seed=seed, output=output,
        model=model, factors=tuple(factors), design=design, fixed=fixed,
        responses=tuple(responses) or (response,),
        analysis=Analysis(target=target, solve=solve, response=response,
                          validation_runs=validation_runs, limit_checks=limit_checks,
                          fit=fit, traces=traces, side=side, tune=tune, model=model_order,
                          surrogate=surrogate_kind),
        execution=execution,
        refine=_refine(path, top, factors, solve, fit, backend=backend, response=response,
                       recorded=listed, planned=(design_runs(design, len(factors)) or 0) + validation_runs),
    )


def _array_of_tables(path: Path, name: str, raw: Any) -> list:
    if not isinstance(raw, list):
        raise StudyError(path, name, f"expected an array of tables [[{name}]], found {_kind(raw)} {raw!r}")
    return raw


def _response_of(t: _Table, responses: tuple) -> str:
    r = t.str("response", required=True)
    if r not in responses:
        raise t.error("response", f"found {r!r}; must be one of the [[responses]]: "
                                  f"{', '.join(repr(x) for x in responses)}")
    return r


def _constraints(path: Path, raw: Any, responses: tuple) -> tuple:
    """``[[constraints]]``: response, op (``<=`` or ``>=``), value (the overlay and the constrained limits)."""
    out = []
    for i, c in enumerate(_array_of_tables(path, "constraints", raw)):
        t = _Table(path, f"constraints[{i}]", c, ("response", "op", "value"))
        r = _response_of(t, responses)
        op = t.str("op", required=True)
        if op not in ("<=", ">="):
            raise t.error("op", f"found {op!r}; allowed: '<=', '>='")
        out.append({"response": r, "op": op, "value": t.number("value", required=True)})
    return tuple(out)


def _desirability(path: Path, raw: Any, responses: tuple) -> tuple:
    """``[[desirability]]``: response, goal, low, high, target (goal "target"), weight, importance."""
    out = []
    seen = set()
    for i, c in enumerate(_array_of_tables(path, "desirability", raw)):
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


def _execution(path: Path, raw: Any) -> Execution:
    """``[execution]``; ``backend`` is accepted as the old name of ``executor``, not both."""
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


def _check_sizes(path: Path, design: DesignSpec, k: int, validation_runs: int, max_runs: int) -> None:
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


def _get_model(path: Path, model: str):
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


def _limit_checks(an: _Table, factors: list[Factor], solve: str | None,
                  name: str = "limit_checks") -> tuple[dict[str, float], ...]:
    if solve is None:
        return ()
    others = [f for f in factors if f.name != solve]
    if not an.has(name):
        # a grid over the other factors' region: the check sees all of it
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


#: ``[refine] kind`` when left out and the model declares no maximum the study records
DEFAULT_REFINE_KIND = "gp"
#: most training runs refinement fits a Gaussian-process kind to: each fit costs O(n^3) per
#: likelihood evaluation, about 4 min of a round's fits on 1,000 runs of three components
MAX_GP_TRAINING = 2000


def _refine(path: Path, top: _Table, factors: list[Factor], solve: str | None,
            fit: bool, backend=None, response: str | None = None,
            recorded: tuple = (), planned: int = 0) -> Refine | None:
    """The ``[refine]`` table, or None when the study has none."""
    if "refine" not in top.data:
        return None
    t = _Table(path, "refine", top.data["refine"],
               ("tolerance", "budget", "batch", "grid", "kind", "confidence", "components",
                "component_kind"))
    if solve is None:
        raise StudyError(path, "refine", "refinement needs [analysis] solve (the factor whose "
                                         "limit is refined)")
    if not fit:
        raise StudyError(path, "refine", "refinement needs [analysis] fit = true")
    tolerance = t.number("tolerance", 0.01)
    if not 0.0 < tolerance < 1.0:
        raise t.error("tolerance", f"expected a relative error in (0, 1), e.g. 0.01 for 1 %, "
                                   f"found {tolerance:g}")
    budget = t.int("budget", 200, minimum=0)
    batch = t.int("batch", 8, minimum=1)
    confidence = t.number("confidence", 0.95)
    if not 0.5 < confidence < 1.0:
        raise t.error("confidence", f"expected a level in (0.5, 1), e.g. 0.95, found {confidence:g}")
    from surrogate.kinds import KINDS

    kinds = tuple(KINDS)
    declared = tuple(backend.maxima.get(response, ()))
    # the model's declared components, when the study records every one of them
    auto = declared if declared and all(c in recorded for c in declared) else ()
    default = "maximum" if auto else DEFAULT_REFINE_KIND
    kind = t.choice("kind", kinds, default)
    components: tuple = ()
    component_kind = "gp"
    if kind == "maximum":
        raw_c = t.data.get("components", list(declared))
        if (not isinstance(raw_c, list) or len(raw_c) < 2
                or not all(isinstance(c, str) for c in raw_c)):
            raise t.error("components", "kind = \"maximum\" needs at least two component responses "
                                        f"whose maximum {response!r} is, found {raw_c!r}")
        unrecorded = [c for c in raw_c if c not in recorded]
        if unrecorded:
            raise t.error("components", f"{unrecorded[0]!r} is not a recorded response; add "
                                        f"[[responses]] name = {unrecorded[0]!r} (recorded: "
                                        f"{', '.join(recorded)})")
        if response in raw_c or len(set(raw_c)) != len(raw_c):
            raise t.error("components", f"components must be distinct responses other than "
                                        f"{response!r}, found {raw_c!r}")
        components = tuple(raw_c)
        component_kind = t.choice("component_kind", tuple(k for k in kinds if k != "maximum"), "gp")
    elif "components" in t.data or "component_kind" in t.data:
        key = "components" if "components" in t.data else "component_kind"
        raise t.error(key, f"only kind = \"maximum\" takes {key} (kind is {kind!r})")
    others = [f for f in factors if f.name != solve]
    if not others:
        raise StudyError(path, "refine", "refinement needs at least one factor besides "
                                         f"[analysis] solve = {solve!r}")
    raw = t.data.get("grid", GRID_LEVELS)
    bad = t.error("grid", f"expected a level count >= 2, one per other factor "
                          f"({', '.join(f.name for f in others)}), or an array of points, "
                          f"found {raw!r}")
    if isinstance(raw, bool):
        raise bad
    if isinstance(raw, int):
        raw = [raw] * len(others)
    if isinstance(raw, list) and raw and all(isinstance(x, int) and not isinstance(x, bool)
                                             for x in raw):
        if len(raw) != len(others) or any(x < 2 for x in raw):
            raise bad
        levels = tuple(raw)
        grid = grid_points(others, levels)
    elif isinstance(raw, list) and raw:
        # explicit points, as [analysis] limit_checks takes them
        grid = _limit_checks(t, factors, solve, name="grid")
        levels = None
    else:
        raise bad
    gp_like = kind == "gp" or (kind == "maximum" and component_kind == "gp")
    if gp_like and planned + budget > MAX_GP_TRAINING:
        raise t.error("kind", f"{kind!r} fits Gaussian processes to every training run: "
                              f"{planned:,} design and validation runs + budget {budget:,} = "
                              f"{planned + budget:,}, more than {MAX_GP_TRAINING:,} (each fit grows as "
                              "n^3: hours here); use a smaller design or budget, kind = \"quadratic\", "
                              "or no [refine]")
    return Refine(tolerance=tolerance, budget=budget, batch=batch, grid=grid,
                  grid_levels=levels, kind=kind, confidence=confidence,
                  components=components, component_kind=component_kind)
