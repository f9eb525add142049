"""What a study is: a tree of frozen dataclasses, and its versioned hash.

:class:`Study` holds its :class:`Factor` tuple, the ``[design]`` spec, the fixed
parameters, the responses, :class:`Analysis`, :class:`Execution` and
:class:`Refine`; :meth:`Study.hash` is the sha256 of its canonical form
(:data:`HASH_VERSION`). :func:`doe.study.load_study` makes one from a file.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Mapping

from doe.designs import DesignSpec

#: most runs a design or a validation set may have unless ``[execution] max_runs`` says otherwise:
#: far beyond any response-surface study, far below what exhausts a machine's memory
DEFAULT_MAX_RUNS = 100_000
#: [analysis] side: the largest ("upper") or smallest ("lower") feasible value of solve
LIMIT_SIDES = ("upper", "lower")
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
    verify : int
        Fresh space-filling points of the other factors where the refined limit is
        checked against the simulator after refinement stops (``verify.csv``).
    verify_jumps : int
        Most jumps of the refined limit (:mod:`doe.limit_jumps`) whose two sides are
        checked against the simulator after refinement stops (``verify_jumps.csv``).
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
    verify: int = 25
    verify_jumps: int = 6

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
        cluster (``[execution] executor``, also accepted as ``backend``).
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
class ReportOptions:
    """The ``[report]`` table: what ``doe run`` and ``doe report`` write beside ``report.html``.

    Attributes
    ----------
    svg : bool
        Write an SVG copy of every figure and workspace map beside its PNG
        (``report.html`` embeds the PNG; the SVG is for print and editing).
        ``doe run --svg`` and ``doe report DIR --svg`` ask for it once.
    """

    svg: bool = False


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
    #: ``[report]``: the formats of the figures (it shapes no result: not in :meth:`hash`)
    report: ReportOptions = field(default_factory=ReportOptions)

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
        execution, the ``[report]`` formats). ``[analysis] tune`` is in it: ``surrogate.json``'s question records it.

        Parameters
        ----------
        fingerprint : str
            The model's fingerprint of the prepared model, so that a changed
            model source changes the hash too.
        """
        d = self.to_dict()
        for volatile in ("path", "output", "description", "execution", "report"):
            d.pop(volatile)
        blob = json.dumps({"hash_version": HASH_VERSION, "study": d, "fingerprint": fingerprint},
                          sort_keys=True, default=str)
        return hashlib.sha256(blob.encode()).hexdigest()


#: version of the canonical form :meth:`Study.hash` hashes: bump it whenever a change of the
#: schema changes :meth:`Study.to_dict` (a new key, a new default), so that every study hashes anew
HASH_VERSION = 3

#: Model orders of ``[analysis] model`` (surrogate.fit's ``model=``).
MODEL_ORDERS = ("quadratic", "first-order", "interaction")
