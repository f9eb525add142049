"""A study campaign from start to finish: what ``doe design`` and the campaign of ``doe run`` do.

:func:`prepare_design` validates a study against its model and makes its
design without touching the disk; :func:`run_campaign` then, in the output
folder, simulates what the result store does not hold yet, writes the tables,
fits and checks the surrogate and analyses the workspace. The campaign knows
nothing of the report: :func:`doe.pipeline.run_study` (``doe run``) composes
the campaign, the workspace maps and the report. Every output file is
described in ``docs/outputs.md``.

Order of a campaign (nothing is written before the first four pass)::

    load + validate study -> model.prepare -> workspace check -> design + domain check
    -> lock folder -> design.csv -> simulate missing design runs -> results.csv
    -> validation set -> validation.csv -> fit, validate, limit checks -> surrogate.json
    -> nominal outputs, traces -> workspace.json -> timings.json
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np
import pandas as pd

from doe.design import (check_domain, design_table, make_design, points_for_backend, to_natural,
                        validation_points)
from doe.errors import USER_ERRORS, HobmError, ParameterError, StudyError, TrajectoryError
from doe.store import ResultStore, StoredRun, run_key, write_csv, write_json
from doe.study import Study, load_study
from sim_backend.model import has_capability


@dataclass(frozen=True)
class ProgressEvent:
    """What a progress callback is told after every committed chunk.

    Attributes
    ----------
    phase : str
        ``"design"``, ``"validation"`` or ``"limit"``.
    done, total : int
        Runs finished and to simulate in this phase of this invocation.
    elapsed : float
        Seconds since the phase started [s].
    """

    phase: str
    done: int
    total: int
    elapsed: float


ProgressCallback = Callable[[ProgressEvent], None]


@dataclass(frozen=True)
class Plan:
    """A validated study with its prepared model and design (nothing written yet).

    Attributes
    ----------
    study : Study
    backend : Backend
    prepared : object
    fingerprint : str
    coded, natural : DataFrame of shape (n_runs, n_factors)
    table : DataFrame
        The ``design.csv`` table.
    """

    study: Study
    backend: Any
    prepared: Any
    fingerprint: str
    coded: pd.DataFrame
    natural: pd.DataFrame
    table: pd.DataFrame

    def write_design(self, out) -> Path:
        """Write ``design.csv`` into ``out`` (created if needed) and return its path."""
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        return write_csv(self.table, out / "design.csv")


@dataclass(frozen=True)
class RunSummary:
    """What :func:`run_study` did.

    Attributes
    ----------
    out : Path
        The output folder.
    runs_total : int
        Design runs.
    runs_simulated : int
        Simulations done in this invocation (design, validation and limit checks).
    runs_failed : list of dict
        ``{"run_id", "reason"}`` of each failed design run (left out of the fit).
    timings : dict
        The content of ``timings.json``.
    files : list of Path
        Files written.
    surrogate : object or None
        The fitted ``surrogate.ResponseSurface``.
    workspace : sim_backend.workspace.WorkspaceAnalysis or None
        The analysis behind ``workspace/workspace.json`` (models with a task).
    clock : Timings or None
        The campaign's timings, for whoever writes ``timings.json`` again later
        (``doe run`` adds the maps' and the report's seconds).
    """

    out: Path
    runs_total: int
    runs_simulated: int
    runs_failed: list
    timings: dict
    files: list = field(default_factory=list)
    surrogate: Any = None
    workspace: Any = None
    clock: Any = None


@dataclass
class Timings:
    """The content of ``timings.json`` as it grows: seconds per phase, counts, notes.

    Attributes
    ----------
    t_start : float
        ``time.perf_counter()`` at the start of the invocation [s].
    phases : dict of str to float
        Seconds per phase, in the order they ran [s].
    notes : list of str
    counts : dict
        The campaign's counts (runs, steps, workers, executor, seed, study hash).
    """

    t_start: float
    phases: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)
    counts: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """``timings.json`` now: ``total`` is the time since ``t_start`` [s]."""
        return {"phases": {k: round(v, 6) for k, v in self.phases.items()},
                "total": round(time.perf_counter() - self.t_start, 6),
                **self.counts, "notes": self.notes}

    def write(self, out) -> Path:
        """Write ``out/timings.json``."""
        return write_json(self.to_dict(), Path(out) / "timings.json")


def prepare_design(study, backend=None) -> Plan:
    """Validate ``study`` against its model and make its design; write nothing.

    Parameters
    ----------
    study : Study or str or Path
        A loaded study or a study file.
    backend : Backend, optional
        Default: ``sim_backend.registry.get_backend(study.model)``.

    Raises
    ------
    HobmError
        A bad study (StudyError), fixed parameters the model refuses
        (ParameterError), a task outside the workspace (TrajectoryError), a design
        leaving the physical domain (DesignError).
    """
    if not isinstance(study, Study):
        study = load_study(study, backend=backend)
    if backend is None:
        from sim_backend.registry import get_backend

        backend = get_backend(study.model)
    try:
        prepared = backend.prepare(dict(study.fixed))
        if has_capability(backend, "task"):
            # the HOBM and the LWR must both follow the path (paper §3): refuse it here
            from sim_backend.workspace import check_task

            check_task(backend.task(prepared))
    except ParameterError as exc:
        # say it as a study-file error: the file and the key the value came from
        p = backend.parameters.get(exc.key) if exc.key else None
        if p is None:
            raise StudyError(study.path, None, str(exc)) from None
        raise StudyError(study.path, f"{p.section}.{exc.key}", exc.detail) from None
    except TrajectoryError as exc:
        raise StudyError(study.path, "trajectory", str(exc)) from None
    coded = make_design(study.design, study.factors, study.seed)
    natural = to_natural(coded, study.factors)
    check_domain(natural, study.factors, backend.parameters, study.design, study.path)
    return Plan(study, backend, prepared, backend.fingerprint(prepared), coded, natural,
                design_table(coded, study.factors))


def default_workers() -> int:
    """Cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


class _Campaign:
    """Simulates points missing from the store, committing chunk by chunk."""

    def __init__(self, plan: Plan, store: ResultStore, executor, batch_size: int | None,
                 progress: ProgressCallback | None):
        self.plan, self.store, self.executor = plan, store, executor
        self.batch_size, self.progress = batch_size, progress
        self.runs_simulated = 0
        self.steps_simulated = 0

    def keys(self, points: Sequence[dict]) -> list[str]:
        return [run_key(self.plan.fingerprint, p) for p in points]

    def ensure(self, points: Sequence[dict], kind: str, force: Sequence[bool] | None = None,
               on_chunk: Callable[[list[int], list], None] | None = None,
               quiet: bool = False) -> dict[str, StoredRun]:
        """Make sure every point is in the store; return the stored runs by key.

        ``force[i]`` re-simulates point i even if stored (a missing trace);
        ``on_chunk(indices, outcomes)`` sees each chunk's raw outcomes before
        they are committed (to write traces first); ``quiet`` tells the
        progress callback nothing (single root-finding evaluations: the caller
        reports per limit point instead).
        """
        keys = self.keys(points)
        stored = self.store.get_many(keys)
        todo: dict[str, int] = {}  # key -> first index; repeated points are simulated once
        for i, k in enumerate(keys):
            if (k not in stored or (force is not None and force[i])) and k not in todo:
                todo[k] = i
        if todo:
            idx = list(todo.values())
            bs = self.batch_size or self.executor.default_batch_size(len(idx))
            chunks_idx = [idx[j:j + bs] for j in range(0, len(idx), bs)]
            chunks = [[points[i] for i in ch] for ch in chunks_idx]
            t0, done = time.perf_counter(), 0
            progress = None if quiet else self.progress
            if progress:
                progress(ProgressEvent(kind, 0, len(idx), 0.0))
            for c, outcomes in self.executor.map(chunks, traces=on_chunk is not None):
                if on_chunk is not None:
                    on_chunk(chunks_idx[c], outcomes)
                rows = [StoredRun(keys[i], points[i], o.status, dict(o.responses), o.reason or "",
                                  int(o.steps), kind) for i, o in zip(chunks_idx[c], outcomes)]
                self.store.put_many(rows)
                for r in rows:
                    stored[r.key] = r
                done += len(rows)
                self.runs_simulated += len(rows)
                self.steps_simulated += sum(r.steps for r in rows)
                if progress:
                    progress(ProgressEvent(kind, done, len(idx), time.perf_counter() - t0))
        return stored


def _events_table(plan: Plan, points: Sequence[dict], run_ids: Sequence[int]) -> pd.DataFrame:
    """``traces/events.csv``: each design run's instants the model names (e.g. ``stop_time``) [s].

    The model computes them from the point alone (``model.events``), so the
    report can mark them on the traces without knowing how the model moves.
    """
    rows = []
    for rid, point in zip(run_ids, points):
        try:
            ev = plan.backend.events(plan.prepared, point)
        except USER_ERRORS:  # a point the model refuses: its run failed, it has no trace
            ev = {}
        rows.append({"run_id": rid, **ev})
    return pd.DataFrame(rows)


def _results_table(natural: pd.DataFrame, factors, responses: Sequence[str], keys: list[str],
                   stored: dict[str, StoredRun]) -> pd.DataFrame:
    table = pd.DataFrame({"run_id": np.arange(1, len(natural) + 1)})
    for f in factors:
        table[f.name] = natural[f.name].to_numpy(dtype=float)
    for r in responses:
        table[r] = [float(stored[k].responses.get(r, math.nan)) for k in keys]
    table["status"] = [stored[k].status for k in keys]
    table["reason"] = [stored[k].reason for k in keys]
    return table


def run_campaign(study, out=None, workers: int | None = None, executor: str | None = None,
                 scheduler: str | None = None, progress: ProgressCallback | None = None,
                 batch_size: int | None = None, backend=None,
                 then: Callable[[RunSummary], RunSummary] | None = None) -> RunSummary:
    """Run a study's campaign, everything but the maps and the report (see the module docstring).

    Parameters
    ----------
    study : Study or str or Path
    out : str or Path, optional
        Output folder (default: the study's ``[study] output``).
    workers : int, optional
        Local simulation threads (default: ``[execution] workers``, else all cores).
    executor : {"local", "dask"}, optional
        What runs the simulations (default: ``[execution] executor``).
    scheduler : str, optional
        Dask scheduler address (default: ``[execution] scheduler``).
    progress : callable, optional
        Called with a :class:`ProgressEvent` after each committed chunk.
    batch_size : int, optional
        Runs per committed chunk (default: ``[execution] batch_size``, else chosen
        by the executor).
    backend : Backend, optional
        Default: the registry's backend for ``[study] model``.
    then : callable, optional
        Called with the campaign's summary while the folder is still locked, and
        its result returned: :func:`doe.pipeline.run_study` draws the maps and the
        report there, so no second ``doe run`` can change the folder under them.

    Returns
    -------
    RunSummary

    Raises
    ------
    HobmError
        Any user mistake, before the output folder is created; StoreError when
        another run holds the folder.
    """
    clock = Timings(time.perf_counter())
    plan = prepare_design(study, backend=backend) if not isinstance(study, Plan) else study
    study = plan.study
    clock.phases["import"] = time.perf_counter() - clock.t_start  # loading the model and its libraries

    ex = study.execution
    if workers is not None and workers < 1:
        raise HobmError(f"--workers must be >= 1, found {workers}")
    kind = executor or ex.executor
    n_workers = workers or ex.workers or default_workers()
    out = Path(out) if out is not None else study.output
    from doe.execution import make_executor

    # connect to a cluster before creating anything, so a wrong address leaves no folder
    exe = make_executor(kind, plan.backend, plan.prepared, n_workers, scheduler or ex.scheduler)
    try:
        out.mkdir(parents=True, exist_ok=True)
        with ResultStore(out) as store:
            summary = _campaign(plan, store, exe, out, batch_size or ex.batch_size, progress, clock)
            return then(summary) if then is not None else summary
    finally:
        exe.close()


def _campaign(plan: Plan, store: ResultStore, exe, out: Path, batch_size, progress,
              clock: Timings) -> RunSummary:
    phases, notes = clock.phases, clock.notes
    study, factors = plan.study, plan.study.factors
    an = study.analysis
    files: list[Path] = []
    camp = _Campaign(plan, store, exe, batch_size, progress)

    t = time.perf_counter()
    files.append(plan.write_design(out))
    study_hash = study.hash(plan.fingerprint)
    info = {"study": study.to_dict(), "fingerprint": plan.fingerprint, "study_hash": study_hash}
    if hasattr(plan.backend, "declarations"):
        # what the model declares (defaults, report sections): the report reads it here
        info["model"] = plan.backend.declarations()
    files.append(write_json(info, out / "study.json"))
    phases["design"] = time.perf_counter() - t

    # -- design runs ------------------------------------------------------
    t = time.perf_counter()
    points = points_for_backend(plan.natural, factors)
    keys = camp.keys(points)
    run_ids = list(range(1, len(points) + 1))
    force = on_chunk = None
    if an.traces:
        tdir = out / "traces"
        tdir.mkdir(exist_ok=True)
        # a run needs simulating again if any run id sharing its point lacks its trace
        ids_by_key: dict[str, list[int]] = {}
        for rid, k in zip(run_ids, keys):
            ids_by_key.setdefault(k, []).append(rid)
        missing = {k for k, ids in ids_by_key.items()
                   if not all((tdir / f"{i}.csv").exists() for i in ids)}
        force = [k in missing for k in keys]

        def on_chunk(indices, outcomes):
            # traces land before their run is committed: a stored run always has its trace
            for i, o in zip(indices, outcomes):
                trace = o.extra.get("trace") if o.extra else None
                if trace is None:
                    continue
                for rid in ids_by_key[keys[i]]:
                    write_csv(trace, tdir / f"{rid}.csv")

    stored = camp.ensure(points, "design", force=force, on_chunk=on_chunk)
    if an.traces and has_capability(plan.backend, "events"):
        files.append(write_csv(_events_table(plan, points, run_ids), tdir / "events.csv"))
    results = _results_table(plan.natural, factors, study.responses, keys, stored)
    files.append(write_csv(results, out / "results.csv"))
    failed = [{"run_id": int(r.run_id), "reason": r.reason}
              for r in results.itertuples() if r.status != "done"]

    # -- validation set ---------------------------------------------------
    validation = None
    if an.validation_runs and an.fit:  # held-out runs only serve to judge a surrogate
        vnat = validation_points(factors, an.validation_runs, study.seed)
        vpoints = points_for_backend(vnat, factors)
        vkeys = camp.keys(vpoints)
        vstored = camp.ensure(vpoints, "validation")
        validation = _results_table(vnat, factors, study.responses, vkeys, vstored)
        files.append(write_csv(validation, out / "validation.csv"))
    phases["simulate"] = time.perf_counter() - t

    # -- surrogate --------------------------------------------------------
    t = time.perf_counter()
    rs = None
    if an.fit:
        rs, more = _fit(plan, camp, results, validation, study_hash, out, notes, phases)
        files.extend(more)
    else:
        notes.append("fit skipped ([analysis] fit = false)")
    phases["fit"] = time.perf_counter() - t - phases.get("limit_check", 0.0)

    if has_capability(plan.backend, "nominal_outputs"):
        files.extend(Path(p) for p in plan.backend.write_nominal_outputs(plan.prepared, out) or ())

    # -- workspace margins, areas and placement of the task (paper §3) ------
    analysis = None
    if has_capability(plan.backend, "task"):
        t = time.perf_counter()
        analysis = analyse_workspace(plan.backend.task(plan.prepared), seed=study.seed)
        files.append(write_workspace_json(analysis, out / "workspace"))
        phases["workspace"] = time.perf_counter() - t

    clock.counts = {
        "runs_total": len(points),
        "runs_simulated": camp.runs_simulated,
        "steps_simulated": camp.steps_simulated,
        "runs_failed": failed,
        "workers": exe.workers,
        "executor": exe.name,
        "seed": study.seed,
        "study_hash": study_hash,
    }
    files.append(clock.write(out))
    return RunSummary(out, len(points), camp.runs_simulated, failed, clock.to_dict(), files, rs,
                      analysis, clock)


def analyse_workspace(task, **options):
    """:func:`sim_backend.workspace.analyse_workspace` (imported when a model has a task)."""
    from sim_backend.workspace import analyse_workspace as analyse

    return analyse(task, **options)


def write_workspace_json(analysis, folder) -> Path:
    """Write ``folder/workspace.json`` (the analysis' summary; docs/outputs.md)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    return write_json(analysis.summary(), folder / "workspace.json")


def _fit(plan: Plan, camp: _Campaign, results: pd.DataFrame, validation, study_hash: str,
         out: Path, notes: list, phases: dict):
    import surrogate

    study, an = plan.study, plan.study.analysis
    names = study.factor_names
    done = results[results.status == "done"]
    left_out = results.run_id[results.status != "done"].tolist()
    if left_out:
        notes.append(f"fit leaves out failed runs {left_out}")
    rs = surrogate.fit(done, names, an.response,
                       coding={f.name: (f.low, f.high) for f in study.factors},
                       units={f.name: f.units for f in study.factors},
                       response_unit=plan.backend.responses.get(an.response, ""),
                       study_hash=study_hash)
    if validation is not None:
        vdone = validation[validation.status == "done"]
        rs.validate(vdone)
    files = []
    t = time.perf_counter()
    if an.limit_checks:
        checks = limit_checks(plan, camp, rs)
        rs.limit_check = checks
        files.append(write_csv(pd.DataFrame(checks), out / "limit_check.csv"))
    phases["limit_check"] = time.perf_counter() - t
    rs.save(out / "surrogate.json")
    files.append(out / "surrogate.json")
    return rs, files


def true_limit(plan: Plan, camp: _Campaign, point: dict[str, float]) -> dict[str, Any]:
    """The simulator's own limit of the solve factor at ``point`` (the other factors).

    The largest (``[analysis] side = "lower"``: smallest) value of
    ``[analysis] solve`` within [low, high] whose response stays at or below
    ``[analysis] target``, found by ``scipy.optimize.brentq`` on the simulator
    (each evaluation one stored run). It assumes the response rises with the
    solve factor (falls, with ``side = "lower"``), so the root is the limit.

    Returns
    -------
    dict
        ``true_limit`` (natural units, NaN when none), ``true_status`` ("inside",
        "all_feasible" (the limit is the range's high end, or low end), "none_feasible", or
        "simulation failed: ..." — the surrogate's vocabulary),
        ``evaluations``.
    """
    from scipy.optimize import brentq

    study, an = plan.study, plan.study.analysis
    solve = study.factor(an.solve)
    evals = [0]

    def g(x: float) -> float:
        nat = {f.name: (x if f.name == an.solve else point[f.name]) for f in study.factors}
        params = {f.parameter: float(nat[f.name]) for f in study.factors}
        run = camp.ensure([params], "limit", quiet=True)[run_key(plan.fingerprint, params)]
        evals[0] += 1
        if run.status != "done":
            raise _SimFailed(run.reason)
        return float(run.responses[an.response]) - an.target

    # side "upper": the response rises with the factor, the limit is the largest
    # feasible value; "lower": it falls, the limit is the smallest feasible value.
    # `edge` is the limit when the whole range is feasible, `start` the other end.
    upper = an.side == "upper"
    edge = solve.high if upper else solve.low
    try:
        g_lo, g_hi = g(solve.low), g(solve.high)
        g_edge, g_start = (g_hi, g_lo) if upper else (g_lo, g_hi)
        if g_edge <= 0:
            value, status = edge, "all_feasible"
        elif g_start > 0:
            value, status = math.nan, "none_feasible"
        else:
            value = brentq(g, solve.low, solve.high, xtol=1e-9 * (solve.high - solve.low),
                           rtol=1e-12)
            status = "inside"
    except _SimFailed as exc:
        value, status = math.nan, f"simulation failed: {exc}"
    return {"true_limit": float(value), "true_status": status, "evaluations": evals[0]}


class _SimFailed(Exception):
    pass


def limit_checks(plan: Plan, camp: _Campaign, rs) -> list[dict[str, Any]]:
    """Surrogate limit against the simulator's at each ``[analysis] limit_checks`` point.

    Returns
    -------
    list of dict
        One per point: the other factors' values, ``true_limit``,
        ``surrogate_limit``, ``error`` (surrogate - true, natural units of the
        solve factor), ``true_status``, ``surrogate_status``, ``evaluations``.
    """
    an = plan.study.analysis
    rows = []
    t0 = time.perf_counter()
    if camp.progress:
        camp.progress(ProgressEvent("limit", 0, len(an.limit_checks), 0.0))
    for k, point in enumerate(an.limit_checks, 1):
        row: dict[str, Any] = dict(point)
        row.update(true_limit(plan, camp, point))
        if camp.progress:
            camp.progress(ProgressEvent("limit", k, len(an.limit_checks), time.perf_counter() - t0))
        res = rs.limit(an.solve, target=an.target, side=an.side, at=point)
        value = np.asarray(getattr(res, "value", res), dtype=float).reshape(-1)[0]
        row["surrogate_limit"] = float(value)
        status = getattr(res, "status", "")
        row["surrogate_status"] = str(np.asarray(status).reshape(-1)[0]) if status is not None else ""
        row["error"] = row["surrogate_limit"] - row["true_limit"]
        rows.append(row)
    order = list(an.limit_checks[0]) + ["true_limit", "surrogate_limit", "error", "true_status",
                                        "surrogate_status", "evaluations"]
    return [{k: r[k] for k in order} for r in rows]
