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

Nothing is made again that is current. Every derived file is keyed in
``DIR/manifest.json`` (:class:`doe.outputs.Manifest`) to what it was made
from: the design to the design table of the study, its factors, seed and the
code; the traces to their run; the validation points to the factors, their
number and the seed; the surrogate and limit checks (and refinement) to the
study hash, ``results.csv``, ``validation.csv`` and the code; the workspace
analysis and its maps to the task geometry, the seed and the code. A file is
reused only while its key is unchanged and it is as written (the task check is
skipped with it: a current ``workspace.json`` was made from the same task,
which passed then); everything else of an earlier study is removed.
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

from doe.design import (check_domain, design_blocks, design_table, make_design, points_for_backend, to_natural,
                        validation_points)
from doe.errors import HobmError, ParameterError, ResourceError, StudyError, TrajectoryError, loaded_user_errors
from doe.limits import grid_verification, limit_checks, true_limit  # noqa: F401  (doe.runner.true_limit stays importable)
from doe.outputs import (CAMPAIGN_OUTPUTS, Manifest, atomic_path, code_version, content_key, safe_child,
                         stage_files, write_csv, write_json)
from doe.store import ResultStore, StoredRun, run_key
from doe.summary import ProgressEvent, RunSummary, Timings  # noqa: F401  (their home before doe.summary)
from doe.study import Study, load_study
from sim_backend.model import has_capability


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
    keys : dict of str to str
        Content keys (:func:`doe.outputs.content_key`) of ``"design.csv"`` and,
        for a model with a task, of the workspace analysis (``"workspace"``).
    task : dict or None
        The model's task (models with the ``task`` capability).
    margins : sim_backend.workspace.TaskMargins or None
        The path's margins found by the task check (None when the check was
        skipped), reused by the workspace analysis.
    """

    study: Study
    backend: Any
    prepared: Any
    fingerprint: str
    coded: pd.DataFrame
    natural: pd.DataFrame
    table: pd.DataFrame
    keys: dict = field(default_factory=dict)
    task: Any = None
    margins: Any = None

    def write_design(self, out) -> Path:
        """Write ``design.csv`` into ``out`` (created if needed) and return its path."""
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        return write_csv(self.table, out / "design.csv")


#: the workspace maps drawn from the analysis (by doe.pipeline), keyed as ``workspace.json``
MAP_FILES = tuple(f"workspace/{n}.{e}" for n in ("workspace_top", "workspace_side") for e in ("png", "svg"))

def prepare_design(study, backend=None, reuse: Manifest | None = None) -> Plan:
    """Validate ``study`` against its model and make its design; write nothing.

    Parameters
    ----------
    study : Study or str or Path
        A loaded study or a study file.
    backend : Backend, optional
        Default: ``sim_backend.registry.get_backend(study.model)``.
    reuse : doe.outputs.Manifest, optional
        The manifest of the folder the study will run in (only read): a
        ``design.csv`` current under the design's key is read back instead of
        made again (bit for bit), and the task check is skipped while
        ``workspace/workspace.json`` is current under the workspace key (it was
        made from this same task, which passed the check then).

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
    keys: dict[str, str] = {}
    task = margins = None
    try:
        prepared = backend.prepare(dict(study.fixed))
        if has_capability(backend, "task"):
            # the HOBM and the LWR must both follow the path (paper §3): refuse it here
            task = backend.task(prepared)
            keys["workspace"] = workspace_key(task, study.seed)
            if reuse is None or not reuse._fresh_quiet("workspace/workspace.json", keys["workspace"]):
                from sim_backend.workspace import check_task

                margins = check_task(task)
    except ParameterError as exc:
        raise _study_error(study, backend, exc) from None
    except TrajectoryError as exc:
        raise StudyError(study.path, "trajectory", str(exc)) from None
    sd = study.to_dict()
    keys["design.csv"] = content_key("design", sd["design"], sd["factors"], study.seed, code_version(),
                                     _package_version("pyDOE3"))
    coded = None
    if reuse is not None and reuse._fresh_quiet("design.csv", keys["design.csv"]):
        coded = _coded_from_table(reuse.folder / "design.csv", study.factors)
    if coded is None:
        try:
            coded = make_design(study.design, study.factors, study.seed)
        except MemoryError:
            raise StudyError(study.path, "design", "the design does not fit in this machine's memory; "
                                                   "use fewer runs (see [execution] max_runs)") from None
    natural = to_natural(coded, study.factors)
    check_domain(natural, study.factors, backend.parameters, study.design, study.path)
    if hasattr(backend, "check_run_sizes"):
        # a run whose time history cannot be held is refused now, not stored as failed later
        try:
            backend.check_run_sizes(prepared, points_for_backend(natural, study.factors))
        except ParameterError as exc:
            raise _study_error(study, backend, exc) from None
    return Plan(study, backend, prepared, backend.fingerprint(prepared), coded, natural,
                design_table(coded, study.factors, design_blocks(study.design, len(study.factors))),
                keys, task, margins)


def workspace_key(task, seed: int) -> str:
    """Content key of the workspace analysis of ``task`` with placement ``seed``.

    The analysis (``workspace.json``) and the maps drawn from it depend on the
    task's geometry (path, HOBM and LWR), the placement seed and the code, not
    on the design.
    """
    return content_key("workspace", task, int(seed), code_version())


def _package_version(name: str) -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(name)
    except PackageNotFoundError:
        return "none"


def _natural_from_table(path: Path, factors) -> pd.DataFrame | None:
    """The natural factor values read back from a current ``validation.csv`` (floats round-trip)."""
    try:
        table = pd.read_csv(path)
        return pd.DataFrame(table[[f.name for f in factors]].to_numpy(dtype=float),
                            columns=[f.name for f in factors])
    except (OSError, ValueError, KeyError, pd.errors.ParserError):
        return None


def _coded_from_table(path: Path, factors) -> pd.DataFrame | None:
    """The coded design read back from a current ``design.csv`` (floats round-trip exactly)."""
    try:
        table = pd.read_csv(path)
        coded = table[[f"{f.name}_coded" for f in factors]].to_numpy(dtype=float)
    except (OSError, ValueError, KeyError, pd.errors.ParserError):
        return None
    return pd.DataFrame(coded, columns=[f.name for f in factors])


def _surrogate_error() -> type[Exception]:
    """``surrogate.SurrogateError``, imported when asked for (a campaign that does not fit never is)."""
    from surrogate.errors import SurrogateError

    return SurrogateError


def _study_error(study: Study, backend, exc: ParameterError) -> StudyError:
    """A model's ParameterError said as a study-file error: the file and the key the value came from."""
    p = backend.parameters.get(exc.key) if exc.key else None
    if p is None:
        return StudyError(study.path, None, str(exc))
    factor = next((i for i, f in enumerate(study.factors) if f.parameter == exc.key), None)
    key = f"factors[{factor}]" if factor is not None and exc.key not in study.fixed else f"{p.section}.{exc.key}"
    return StudyError(study.path, key, exc.detail or str(exc))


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
        #: wall time spent waiting on the executor's batches [s] (``simulation_seconds``)
        self.simulation_seconds = 0.0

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
        # a stored row that fails its checksum or lacks a response counts as missing
        stored = self.store.get_many(keys, require=(*self.plan.study.responses,
                                                    self.plan.study.analysis.response))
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
            for c, outcomes in self._timed(_out_of_memory_is_fatal(
                    self.executor.map(chunks, traces=on_chunk is not None))):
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

    def _timed(self, results):
        """Yield ``results``, adding the wall time each item takes to arrive to :attr:`simulation_seconds`.

        Only the executor's own time is counted (a local batch's run, a Dask
        chunk's wait): what the caller does with each chunk between two items
        (traces, store commits, progress) is not simulation.
        """
        it = iter(results)
        while True:
            t = time.perf_counter()
            try:
                item = next(it)
            except StopIteration:
                self.simulation_seconds += time.perf_counter() - t
                return
            self.simulation_seconds += time.perf_counter() - t
            yield item


def _out_of_memory_is_fatal(results):
    """Yield ``results``; a MemoryError ends the campaign in one line (nothing is stored for its chunk).

    Running out of memory is the machine's state, not the run's result: a run
    stored as failed for it would never be simulated again.
    """
    try:
        yield from results
    except MemoryError:
        raise ResourceError("out of memory while simulating: nothing was stored for the runs in progress; "
                            "run again with fewer --workers or a smaller [execution] batch_size") from None


def _events_table(plan: Plan, points: Sequence[dict], run_ids: Sequence[int]) -> pd.DataFrame:
    """``traces/events.csv``: each design run's instants the model names (e.g. ``stop_time``) [s].

    The model computes them from the point alone (``model.events``), so the
    report can mark them on the traces without knowing how the model moves.
    """
    rows = []
    for rid, point in zip(run_ids, points):
        try:
            ev = plan.backend.events(plan.prepared, point)
        except loaded_user_errors():  # a point the model refuses: its run failed, it has no trace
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
    if isinstance(study, Plan):
        plan = study
    else:
        if not isinstance(study, Study):
            study = load_study(study, backend=backend)
        where = Path(out) if out is not None else study.output
        # what this folder already designed (and checked) under the same keys is not redone
        plan = prepare_design(study, backend=backend, reuse=Manifest(where) if where.is_dir() else None)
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
    study_hash = study.hash(plan.fingerprint)
    points = points_for_backend(plan.natural, factors)
    keys = camp.keys(points)
    # no file of another study survives this run, even if it stops half-way; a trace
    # stays while it belongs to the same run (its key), whatever study wrote it
    man = Manifest(out, study=study_hash)
    # files kept across studies while what they are made from is the same: a trace
    # (its run), the workspace analysis and its maps (the task geometry and the seed)
    carry = ({f"traces/{i}.csv": k for i, k in enumerate(keys, 1)} if an.traces else {})
    ws_key = plan.keys.get("workspace")
    if ws_key is not None:
        carry.update({n: ws_key for n in ("workspace/workspace.json", *MAP_FILES)})
    man.remove_foreign(study_hash, keys=carry)
    man.save()
    made: dict[str, str] = {}  # file -> content key, for the files keyed by more than the study

    t = time.perf_counter()
    files.append(plan.write_design(out))
    if "design.csv" in plan.keys:  # a plan made elsewhere (doe augment) may carry no content keys
        made["design.csv"] = plan.keys["design.csv"]
    info = {"study": study.to_dict(), "fingerprint": plan.fingerprint, "study_hash": study_hash}
    from doe.versions import software_versions

    info["versions"] = software_versions()  # what the report's conditions block names
    if hasattr(plan.backend, "declarations"):
        # what the model declares (defaults, report sections): the report reads it here
        info["model"] = plan.backend.declarations()
    files.append(write_json(info, out / "study.json"))
    phases["design"] = time.perf_counter() - t

    # -- design runs ------------------------------------------------------
    t = time.perf_counter()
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
                   if not all(man.is_fresh(f"traces/{i}.csv", k) for i in ids)}
        force = [k in missing for k in keys]

        def on_chunk(indices, outcomes):
            # traces land before their run is committed: a stored run always has its trace
            for i, o in zip(indices, outcomes):
                trace = o.extra.get("trace") if o.extra else None
                if trace is None:
                    continue
                for rid in ids_by_key[keys[i]]:
                    write_csv(trace, safe_child(tdir, str(rid), ".csv"))
                    man.record(f"traces/{rid}.csv", keys[i])
            man.save()

    stored = camp.ensure(points, "design", force=force, on_chunk=on_chunk)
    if an.traces and has_capability(plan.backend, "events"):
        files.append(write_csv(_events_table(plan, points, run_ids), tdir / "events.csv"))
    results = _results_table(plan.natural, factors, study.responses, keys, stored)
    if "block" in plan.table.columns:  # a blocked design: the fit's block column
        results.insert(1 + len(factors), "block", plan.table["block"].to_numpy())
    if "augment" in plan.table.columns:  # doe augment: what added each run (doe.augment)
        results["augment"] = plan.table["augment"].to_numpy()
    files.append(write_csv(results, out / "results.csv"))
    failed = [{"run_id": int(r.run_id), "reason": r.reason}
              for r in results.itertuples() if r.status != "done"]

    # -- validation set ---------------------------------------------------
    validation = None
    if an.validation_runs and an.fit:  # held-out runs only serve to judge a surrogate
        # the seeded validation points depend on the factors' ranges, their number and the seed
        sd = study.to_dict()
        vkey = content_key("validation_points", sd["factors"], an.validation_runs, study.seed,
                           code_version(), _package_version("pyDOE3"))
        vnat = (_natural_from_table(out / "validation.csv", factors)
                if man.is_fresh("validation.csv", vkey) else None)
        if vnat is None:
            vnat = validation_points(factors, an.validation_runs, study.seed)
        vpoints = points_for_backend(vnat, factors)
        vkeys = camp.keys(vpoints)
        vstored = camp.ensure(vpoints, "validation")
        validation = _results_table(vnat, factors, study.responses, vkeys, vstored)
        files.append(write_csv(validation, out / "validation.csv"))
        made["validation.csv"] = vkey
    phases["simulate"] = time.perf_counter() - t

    # -- surrogate --------------------------------------------------------
    t = time.perf_counter()
    rs = fit_error = None
    if an.fit:
        # made from the tables and everything else the study hash covers (the limit
        # checks' and refinement's runs too: the model's fingerprint is in it), and the code
        fit_key = content_key("fit", study_hash, out / "results.csv",
                              out / "validation.csv" if validation is not None else None, code_version())
        fit_files = ["surrogate.json"] + (["limit_check.csv"] if an.limit_checks else []) + (
            ["refine.csv", "limits.csv", "verify.csv", "surrogate_quadratic.json"] if study.refine is not None else [])
        if man.all_fresh(fit_files, fit_key):
            phases["limit_check"] = 0.0
            if study.refine is not None:
                phases["refine"] = 0.0
            notes.append(f"{' and '.join(n for n in fit_files if n in ('surrogate.json', 'limit_check.csv'))}"
                         f"{' (and the refinement)' if study.refine is not None else ''} kept: "
                         "made from these same tables")
        else:
            try:
                rs, more = _fit(plan, camp, results, validation, study_hash, out, notes, phases)
            except _surrogate_error() as exc:  # evaluated only when something was raised
                # the runs and their reasons are on disk; the report shows them, the command fails
                fit_error = f"fit impossible: {exc}"
                notes.append(fit_error)
            else:
                files.extend(more)
                made.update({Path(f).relative_to(out).as_posix(): fit_key for f in more})
    else:
        notes.append("fit skipped ([analysis] fit = false)")
    phases["fit"] = (time.perf_counter() - t - phases.get("limit_check", 0.0)
                     - phases.get("refine", 0.0))

    if has_capability(plan.backend, "nominal_outputs"):
        with stage_files(out) as staged:  # the backend writes plain files: rename them in whole
            staged.extend(plan.backend.write_nominal_outputs(plan.prepared, staged.folder) or ())
        files.extend(staged.final)

    # -- workspace margins, areas and placement of the task (paper §3) ------
    analysis = None
    if ws_key is not None:
        t = time.perf_counter()
        # kept only with the maps drawn from it (doe.pipeline draws and records them)
        if man.all_fresh(("workspace/workspace.json", *MAP_FILES), ws_key):
            notes.append("workspace/workspace.json and its maps kept: same task geometry")
        else:
            # the path check's margins are the analysis' (same task, default thresholds)
            analysis = analyse_workspace(plan.task, seed=study.seed, margins=plan.margins)
            files.append(write_workspace_json(analysis, out / "workspace"))
            made["workspace/workspace.json"] = ws_key
        phases["workspace"] = time.perf_counter() - t

    notes.extend(store.warnings)  # stored rows that could not be trusted were simulated again
    # what this run made is keyed to what it was made from (else to its study); the rest of
    # an earlier run goes (a surrogate after `fit = false`, traces of runs no longer in the
    # design, maps of an analysis made again: doe.pipeline draws them after the campaign)
    for f in files:
        name = Path(f).relative_to(out).as_posix()
        man.record(name, made.get(name, study_hash))
    man.remove_stale(patterns=CAMPAIGN_OUTPUTS)
    clock.simulation = camp.simulation_seconds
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
    man.record("timings.json", study_hash)
    man.save()
    return RunSummary(out, len(points), camp.runs_simulated, failed, clock.to_dict(), files, rs,
                      analysis, clock, fit_error, ws_key)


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
    unit = plan.backend.responses.get(an.response, "")
    # the study's question travels with every surrogate.json: doe limit/window/optimum default to it
    question = None if an.solve is None else dict(target=an.target, side=an.side, solve=an.solve,
                                                  response=an.response, unit=unit)
    common = dict(coding={f.name: (f.low, f.high) for f in study.factors},
                  units={f.name: f.units for f in study.factors},
                  response_unit=unit, study_hash=study_hash, question=question)
    if an.surrogate == "quadratic":
        rs = surrogate.fit(done, names, an.response, model=an.model, **common,
                           **({"block": "block"} if "block" in done.columns else {}))
    elif an.surrogate == "maximum":  # the components the model declares (checked at load)
        rs = surrogate.fit(done, names, an.response, kind="maximum",
                           components=list(plan.backend.maxima[an.response]), **common)
    else:
        rs = surrogate.fit(done, names, an.response, kind=an.surrogate, **common)
    if validation is not None:
        vdone = validation[validation.status == "done"]
        rs.validate(vdone)
    files = []
    t = time.perf_counter()
    truths: dict = {}
    if an.limit_checks and study.refine is None:
        checks = limit_checks(plan, camp, rs, truths_out=truths)
        rs.limit_check = checks
        rs.verification = grid_verification(plan, checks)
        files.append(write_csv(pd.DataFrame(checks), out / "limit_check.csv"))
    phases["limit_check"] = time.perf_counter() - t
    files.extend(_fit_other_responses(plan, done, validation, study_hash, out))
    if study.refine is None:
        with atomic_path(out / "surrogate.json") as tmp:
            rs.save(tmp)
        files.append(out / "surrogate.json")
        return rs, files
    # [refine]: surrogate.json becomes the refined surrogate, the paper's quadratic is kept
    from doe.refine import run_refinement

    t = time.perf_counter()
    seen = set(camp.keys(points_for_backend(done[names], study.factors)))
    if validation is not None:
        seen |= set(camp.keys(points_for_backend(vdone[names], study.factors)))
    # the limit checks of the paper's quadratic run after refinement, on the simulator limits it
    # found (warm-started at the refined limit, so far fewer runs than at the quadratic's)
    res, more = run_refinement(
        plan, camp, rs, done, vdone if validation is not None else None,
        common,
        out, seen, known=truths)
    files.extend(more)
    notes.append(f"refinement ({study.refine.kind}) stopped at the {res.stop}: max relative "
                 f"limit error {res.rounds.max_rel_error.iloc[-1]:.3g} on "
                 f"{len(res.limits)} check points after {res.rounds.refine_runs.iloc[-1]} new runs")
    from surrogate.verification import statement

    notes.append(f"headline surrogate.json {statement(res.verification)}")
    phases["refine"] = time.perf_counter() - t
    return res.surrogate, files


def _fit_other_responses(plan: Plan, done: pd.DataFrame, validation, study_hash: str, out: Path) -> list:
    """``surrogate_<response>.json`` for each response ``[[constraints]]`` / ``[[desirability]]`` name.

    Fitted like the primary surrogate (same coding, model order and blocks);
    the report's several-responses section loads them (``surrogate*.json``).
    """
    import surrogate

    study = plan.study
    wanted = [c["response"] for c in (*study.constraints, *study.desirability)]
    files = []
    for r in dict.fromkeys(wanted):
        if r == study.analysis.response:
            continue
        rs = surrogate.fit(done, study.factor_names, r,
                           coding={f.name: (f.low, f.high) for f in study.factors},
                           units={f.name: f.units for f in study.factors},
                           response_unit=plan.backend.responses.get(r, ""),
                           study_hash=study_hash, model=study.analysis.model,
                           **({"block": "block"} if "block" in done.columns else {}))
        if validation is not None:
            rs.validate(validation[validation.status == "done"])
        path = safe_child(out, f"surrogate_{r}", ".json")
        with atomic_path(path) as tmp:
            rs.save(tmp)
        files.append(path)
    return files
