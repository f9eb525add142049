"""The base class of every simulation model, and what a model declares about itself.

A model (the cable-lift HOBM, the coupled LWR + HOBM) subclasses :class:`Model`
and implements :meth:`Model.run_batch` plus the hooks of the capabilities it
declares. The base implements once what every model shares:

* :meth:`Model.prepare`: resolve and check the fixed parameters (hooks
  :meth:`Model._resolve`, :meth:`Model._check`) and fingerprint them;
* :meth:`Model.fingerprint`: sha256 of the model's name, version, engine
  version, source files (:attr:`Model.sources`) and resolved parameters;
* :meth:`Model.failed`: the outcome of a run that failed (every response NaN);
* :meth:`Model.simulate`: one point with its time history;
* :meth:`Model.export_mjcf`, :meth:`Model.task`, :meth:`Model.events`,
  :meth:`Model.write_nominal_outputs`: each checks its capability first and
  refuses with one line (:class:`~sim_backend.errors.CapabilityError`) when the
  model does not declare it.

What a model declares, so that the engine and the report name none of its
factors or responses:

* :attr:`Model.parameters` (:class:`~sim_backend.backend.Parameter`) and
  :attr:`Model.responses` (name -> unit);
* :attr:`Model.capabilities`, a subset of :data:`CAPABILITIES`;
* :attr:`Model.analysis_defaults` (:class:`AnalysisDefaults`): the ``[analysis]``
  defaults of a study of this model (target, solve, side, tune, response);
* :attr:`Model.report_sections` (:class:`ReportSection`): the model-specific
  sections of the report, by kind, with the responses they show;
* :meth:`Model.check_study`: the combinations of a study's settings the model
  refuses before anything runs (a factor a fixed parameter overrides, say).

This module imports no simulator: a model's module does.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

from sim_backend.backend import Parameter, RunOutcome, resolve_parameters
from sim_backend.errors import CapabilityError, ParameterError

#: every capability a model may declare, with what it means
CAPABILITIES: dict[str, str] = {
    "simulate": "simulate one point (simulate(params))",
    "trace": "give each run's time history (run_batch(traces=True), doe simulate --trace, [analysis] traces)",
    "export_mjcf": "export a point's MuJoCo model (export_mjcf(params, path), doe simulate --export-mjcf)",
    "task": "describe a cooperative task for the workspace analysis (task(prepared), doe workspace)",
    "events": "name the instants of a run from its parameters (events(prepared, point), e.g. stop_time)",
    "nominal_outputs": "write files of the fixed parameters besides the DOE tables (write_nominal_outputs)",
}


@dataclass(frozen=True)
class AnalysisDefaults:
    """The ``[analysis]`` defaults of a study of one model, in *parameter* names.

    The study loader turns ``solve`` and ``tune`` into the factors that set
    these parameters; a default whose parameter is not a factor of the study
    does not apply.

    Attributes
    ----------
    target : float or None
        Threshold of the response for limits and windows, in the response's unit;
        None: a study must set ``[analysis] target``.
    solve : str or None
        Parameter whose limit is sought (``[analysis] solve``).
    side : {"upper", "lower"}
        ``"upper"``: the response rises with ``solve``, the limit is its largest
        feasible value; ``"lower"``: the smallest. Applies when ``solve`` does.
    tune : str or None
        Parameter tuned for the feasible window and the optimum (``[analysis] tune``).
    response : str or None
        Main response: the one fitted when a study lists no ``[[responses]]``.
    """

    target: float | None = None
    solve: str | None = None
    side: str = "upper"
    tune: str | None = None
    response: str | None = None

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class ReportSection:
    """A section of the report that a model registers (drawn by ``doe.report``).

    Attributes
    ----------
    kind : str
        What to draw; ``doe.report`` maps each kind to its drawing code:
        ``"oscillation"`` (traces of the HOBM's link angles after the stop, paper
        Fig. 10, and the efforts against the varied factor; needs ``traces/``),
        ``"coupled_torques"`` (the LWR's torques with and without the HOBM,
        paper Fig. 9; needs ``torques.csv``), ``"joint_utilisation"`` (a robot's
        joints against their ratings: ``responses`` the per-joint utilisations, roles
        ``overall``, ``joint``, ``proxy``; needs ``results.csv``, and ``limits.csv``
        with a refined ``maximum`` surrogate for the limit map).
    responses : tuple of str
        Responses the section plots and tabulates.
    roles : mapping of str to str
        Named responses the section's prose uses, e.g. ``{"after_stop": ...,
        "overall": ...}`` for ``"oscillation"``. A ``proxy`` role (a response
        that stands in for the study's question as a utilisation, threshold 1)
        has its simulator limit found on the limit grid (``proxy_limits.csv``).
    trace : mapping of str to str
        Trace columns (name -> unit) the section shows at the question's limit:
        the campaign simulates the nominal point there with its trace and keeps
        these columns (``limit_trace.csv``; the model needs ``"trace"``).
    """

    kind: str
    responses: tuple[str, ...] = ()
    roles: Mapping[str, str] = field(default_factory=dict)
    trace: Mapping[str, str] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        out = {"kind": self.kind, "responses": list(self.responses), "roles": dict(self.roles)}
        if self.trace:  # only where declared: the other models' study.json stays as it is
            out["trace"] = dict(self.trace)
        return out


@dataclass(frozen=True)
class Prepared:
    """Fixed parameters of a study, checked; picklable (models compile lazily per process).

    Attributes
    ----------
    fixed : dict
        The fixed parameters as given.
    resolved : dict
        Every parameter, defaults and derived values filled in.
    fingerprint : str
        :meth:`Model.fingerprint` of this preparation ("" for a single simulated point).
    """

    fixed: dict
    resolved: dict
    fingerprint: str


def failed_outcome(responses: Mapping[str, str] | Sequence[str], reason: str) -> RunOutcome:
    """The outcome of a failed run: every response NaN, and why."""
    return RunOutcome("failed", {k: math.nan for k in responses}, reason)


class Model:
    """Base class of the simulation models (see the module docstring).

    Subclasses set :attr:`name`, :attr:`parameters`, :attr:`responses`,
    :attr:`capabilities`, :attr:`sources`, and implement :meth:`run_batch` and
    the hooks of their capabilities.
    """

    #: study name of the model (``[study] model``)
    name: str = ""
    #: bump when the simulation or the response definitions change: part of every run's key
    version: str = "1"
    #: every settable parameter, by name
    parameters: Mapping[str, Parameter] = {}
    #: response name -> SI unit
    responses: Mapping[str, str] = {}
    #: display names of responses (and of parameters) in figures and tables, e.g.
    #: ``{"peak_tau_max_hobm": "largest LWR joint torque with the HOBM"}``; a name
    #: not listed is shown with its underscores as spaces
    labels: Mapping[str, str] = {}
    #: responses that are exactly the largest of other responses the model reports, e.g.
    #: ``{"peak_effort": ("peak_effort_accelerating", "peak_effort_braking", ...)}``: each
    #: component is smooth where the maximum has a ridge, so a surrogate may fit the components
    #: and take their maximum (``surrogate.fit(..., kind="maximum")``, ``[refine]``)
    maxima: Mapping[str, tuple[str, ...]] = {}
    #: what the model can do, a subset of CAPABILITIES
    capabilities: frozenset[str] = frozenset()
    #: ``[analysis]`` defaults of a study of this model
    analysis_defaults: AnalysisDefaults = AnalysisDefaults()
    #: model-specific sections of the report
    report_sections: tuple[ReportSection, ...] = ()
    #: READMEs of the model's parameters, units and sources, relative to the sim_backend package
    readmes: tuple[str, ...] = ()
    #: files whose bytes enter the fingerprint (MJCF sources)
    sources: tuple[Path, ...] = ()
    #: most memory the arrays of one run may take [bytes] (:meth:`check_run_sizes`)
    max_run_bytes: float = float(1 << 30)

    # ------------------------------------------------------------------ hooks
    def _engine_version(self) -> str:
        """Version of the simulator, part of the fingerprint."""
        return ""

    def _resolve(self, values: Mapping[str, Any], source: str) -> dict[str, Any]:
        """Check parameter values and fill in defaults (and derived values)."""
        return resolve_parameters(self.parameters, values, self.name, source)

    def _check(self, resolved: Mapping[str, Any]) -> None:
        """Refuse fixed parameters the model cannot run (a path outside the workspace, say)."""

    def check_study(self, fixed: Mapping[str, Any], factor_parameters: Sequence[str],
                    responses: Sequence[str]) -> list[tuple[str, str]]:
        """What in a study the model can tell is inconsistent, before anything runs.

        Called by the study loader after each value has been checked on its own:
        this hook judges combinations only the model understands (a factor that a
        fixed parameter overrides, a response the fixed parameters make
        undefined). The base finds nothing.

        Parameters
        ----------
        fixed : mapping of str to object
            The study's fixed parameters (``[model]`` and ``[trajectory]``).
        factor_parameters : sequence of str
            The parameters the factors set.
        responses : sequence of str
            The responses the study measures.

        Returns
        -------
        list of (str, str)
            ``(name, message)`` per problem; ``name`` is a fixed parameter, a
            factor's parameter or a response, and the loader names the study
            key it came from.
        """
        return []

    def _run_bytes(self, resolved: Mapping[str, Any]) -> tuple[float, str, str]:
        """Memory one run of these parameters needs [bytes], the parameter that sets it, and why.

        The base needs nothing beyond the outcome; a model with time histories
        estimates them (steps x bytes per step) without allocating anything.
        """
        return 0.0, "", ""

    def _mjcf(self, resolved: Mapping[str, Any]) -> str:
        raise NotImplementedError

    def _task(self, resolved: Mapping[str, Any]) -> dict:
        raise NotImplementedError

    def _events(self, resolved: Mapping[str, Any]) -> dict[str, float]:
        raise NotImplementedError

    def _nominal_outputs(self, resolved: Mapping[str, Any], folder: Path) -> list[Path]:
        raise NotImplementedError

    # ------------------------------------------------------------------ shared
    def resolve(self, values: Mapping[str, Any], source: str = "parameters") -> dict[str, Any]:
        """Check parameter values and fill in defaults.

        Raises
        ------
        ParameterError
            For an unknown name or a value outside its domain.
        """
        return self._resolve(values, source)

    def prepare(self, fixed: Mapping[str, Any]) -> Prepared:
        """Check fixed parameters (defaults filled in) before anything runs, and fingerprint them.

        Raises
        ------
        ParameterError, TrajectoryError
        """
        resolved = self._resolve(fixed, "fixed parameters")
        self.check_run_sizes(Prepared(dict(fixed), resolved, ""))  # before any array is made
        self._check(resolved)
        return Prepared(dict(fixed), resolved, self._digest(resolved))

    def _digest(self, resolved: Mapping[str, Any]) -> str:
        digest = hashlib.sha256()
        digest.update(f"{self.name}:{self.version}:{self._engine_version()}\n".encode())
        for source in self.sources:
            digest.update(Path(source).read_bytes())
        digest.update(json.dumps(resolved, sort_keys=True).encode())
        return digest.hexdigest()

    def fingerprint(self, prepared: Prepared) -> str:
        """Hex digest of everything that affects a run besides the point.

        The model's name and version, the simulator's version, the source files
        and the resolved fixed parameters. The result store keys each run by
        this digest plus the point, so a changed study never reuses stale runs.
        """
        return prepared.fingerprint

    def check_run_sizes(self, prepared: Prepared, points: Sequence[Mapping[str, Any]] = ({},)) -> None:
        """Refuse, before anything is allocated, a point whose run needs more than :attr:`max_run_bytes`.

        Raises
        ------
        ParameterError
            Naming the parameter that sets the size (``key``), the estimate and the limit.
        """
        def canonical(point):
            return tuple(sorted((k, tuple(x) if isinstance(x, (list, tuple)) else x) for k, x in point.items()))

        # a replicate (a design's centre runs) needs what its first copy needs; the points seen are
        # remembered by hash and index only (10^5 runs' canonical tuples would outweigh the design)
        # (two different points of one hash: the second is simply checked every time it comes)
        seen: dict[int, int] = {}
        for i, point in enumerate(points):
            same = canonical(point)
            j = seen.setdefault(hash(same), i)
            if j != i and canonical(points[j]) == same:
                continue
            v = self._resolve({**prepared.fixed, **point}, "point")
            need, key, why = self._run_bytes(v)
            if not need <= self.max_run_bytes:  # NaN and inf too
                where = f"run {i + 1}: " if len(points) > 1 else ""
                setting = f"{key} = {v[key]!r}: " if key in v else ""
                detail = (f"{where}{setting}{why} need about {need / 2**30:.3g} GiB, more than the "
                          f"{self.max_run_bytes / 2**30:g} GiB one run may take")
                raise ParameterError(f"{detail}", key=key or None, detail=detail)

    def failed(self, reason: str) -> RunOutcome:
        """The outcome of a run that failed: every response NaN, and why."""
        return failed_outcome(self.responses, reason)

    def run_batch(self, prepared: Prepared, points: Sequence[Mapping[str, Any]], nthread: int = 1,
                  traces: bool = False) -> list[RunOutcome]:
        """Evaluate points (overrides of the fixed parameters); one outcome each, in order."""
        raise NotImplementedError

    def require(self, capability: str) -> None:
        """Refuse, in one line, what the model does not declare it can do.

        Raises
        ------
        CapabilityError
        """
        if capability not in self.capabilities:
            can = ", ".join(sorted(self.capabilities)) or "nothing beyond run_batch"
            raise CapabilityError(f"model {self.name!r} cannot {CAPABILITIES.get(capability, capability)}; "
                                  f"it declares: {can}")

    #: fixed parameters every :meth:`simulate` and :meth:`export_mjcf` call starts from
    #: (a study's ``[model]`` and ``[trajectory]``: :meth:`from_study`); empty for the defaults
    study_conditions: Mapping[str, Any] = {}

    @classmethod
    def from_study(cls, path: str | Path) -> "Model":
        """The model under a study's conditions: its ``[model]`` and ``[trajectory]`` tables.

        ``simulate`` and ``export_mjcf`` then start from those values, so that one
        point gives the study's numbers (the model's own defaults are not the
        study's path or settings). Raises ParameterError in one line when the
        file cannot be read, names another model, or sets an unknown parameter.
        """
        import tomllib

        path = Path(path)
        try:
            top = tomllib.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
            raise ParameterError(f"{path}: cannot read the study: {exc}") from None
        named = (top.get("study") or {}).get("model")
        if named is not None and named != cls.name:
            raise ParameterError(f"{path}: [study] model is {named!r}, not {cls.name!r}")
        fixed: dict[str, Any] = {}
        for section in ("model", "trajectory"):
            table = top.get(section) or {}
            if not isinstance(table, dict):
                raise ParameterError(f"{path}: [{section}] must be a table")
            fixed.update(table)
        model = cls()
        model._resolve(fixed, str(path))  # an unknown key or a bad value: one line naming it
        model.study_conditions = dict(fixed)
        return model

    def conditions(self, fixed: Mapping[str, Any]) -> str:
        """One plain sentence of the conditions a study runs under (the report's first screen).

        ``fixed`` holds the study's fixed parameters. The default names each with its
        unit, the trajectory's first; a model overrides it to say what they mean
        (a path's length, say).
        """
        def shown(k):
            v = fixed[k]
            par = self.parameters.get(k)
            unit = getattr(par, "unit", "") or ""
            txt = (f"[{', '.join(f'{x:g}' if isinstance(x, (int, float)) else str(x) for x in v)}]"
                   if isinstance(v, (list, tuple)) else (f"{v:g}" if isinstance(v, float) else str(v)))
            return f"{k} {txt}" + (f" {unit}" if unit and unit not in ("-", "1") else "")

        order = sorted(fixed, key=lambda k: getattr(self.parameters.get(k), "section", "") != "trajectory")
        said = "; ".join(shown(k) for k in order)
        return (f"Set by the study: {said}; every other parameter at the model's default." if said
                else "Every model parameter at its default.")

    def simulate(self, params: Mapping[str, Any], nthread: int = 1) -> RunOutcome:
        """One run; parameters override the defaults. With ``trace``, ``outcome.extra["trace"]``.

        Raises
        ------
        CapabilityError
            Without capability ``simulate``.
        ParameterError, TrajectoryError
            For bad parameters or a path the model cannot follow.
        """
        self.require("simulate")
        params = {**self.study_conditions, **params}
        v = self._resolve(params, "parameters")
        self.check_run_sizes(Prepared(dict(params), v, ""))
        self._check(v)
        return self.run_batch(Prepared(dict(params), v, ""), [{}], nthread,
                              traces="trace" in self.capabilities)[0]

    def export_mjcf(self, params: Mapping[str, Any], path: str | Path) -> Path:
        """Write the model of one point as a self-contained MJCF file and return its path.

        Raises
        ------
        CapabilityError
            Without capability ``export_mjcf``.
        """
        self.require("export_mjcf")
        xml = self._mjcf(self._resolve({**self.study_conditions, **params}, "parameters"))
        path = Path(path)
        path.write_text(xml)
        return path

    def task(self, prepared: Prepared) -> dict:
        """The cooperative task (HOBM, LWR placement, payload path) for the workspace analysis.

        See :mod:`sim_backend.workspace` for the dict's keys.
        """
        self.require("task")
        return self._task(prepared.resolved)

    def events(self, prepared: Prepared, point: Mapping[str, Any]) -> dict[str, float]:
        """Named instants of the run at ``point`` [s] (e.g. ``stop_time``), without simulating."""
        self.require("events")
        return self._events(self._resolve({**prepared.fixed, **point}, "point"))

    def write_nominal_outputs(self, prepared: Prepared, folder: str | Path) -> list[Path]:
        """Write the files a study of this model always produces besides the DOE tables."""
        self.require("nominal_outputs")
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        return self._nominal_outputs(prepared.resolved, folder)

    def declarations(self) -> dict[str, Any]:
        """What the model declares, JSON-ready (``study.json``'s ``model`` entry)."""
        return {
            "name": self.name,
            "capabilities": sorted(self.capabilities),
            **({"maxima": {k: list(v) for k, v in self.maxima.items()}} if self.maxima else {}),
            "analysis_defaults": self.analysis_defaults.to_dict(),
            "report_sections": [s.to_dict() for s in self.report_sections],
            "readmes": list(self.readmes),
        }
