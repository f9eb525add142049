"""``run_campaign``: a study's campaign in its output folder, everything but the report.

Order (nothing is written before the first four pass)::

    load + validate study -> model.prepare -> workspace check -> design + domain check
    -> lock folder -> the steps of doe.campaign.study_steps -> timings.json

Nothing is made again that is current: each step's files are keyed in
``DIR/manifest.json`` to what they were made from (:mod:`doe.campaign.steps`),
and everything else of an earlier study is removed. Every output file is
described in ``docs/outputs.md``.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any, Callable, Sequence

from doe.campaign.plan import Plan, prepare_design
from doe.campaign.simulation import ProgressCallback, SimulationService
from doe.campaign.steps import run_steps
from doe.campaign.study_steps import CAMPAIGN_STEPS, CampaignContext, map_files
from doe.errors import HobmError
from doe.execution import cores, one_blas_thread
from doe.folder.claim import claim_folder, open_session, release_folder
from doe.folder.manifest import CAMPAIGN_OUTPUTS, Manifest
from doe.folder.store import ResultStore
from doe.study import Study, load_study
from doe.summary import RunSummary, Timings


def default_workers() -> int:
    """Simulation threads when neither the study nor the caller says: the cores this process may use."""
    return cores()


@one_blas_thread()  # the fits', GP posteriors' and report's arithmetic (see there)
def run_campaign(study, out=None, workers: int | None = None, executor: str | None = None,
                 scheduler: str | None = None, progress: ProgressCallback | None = None,
                 batch_size: int | None = None, backend=None,
                 then: Callable[[RunSummary], RunSummary] | None = None,
                 draw_maps: Callable[[Any, Path], Sequence[Path]] | None = None,
                 force: bool = False, svg: bool | None = None) -> RunSummary:
    """Run a study's campaign, everything but the report (see the module docstring).

    Parameters
    ----------
    study : Study or Plan or str or Path
    out : str or Path, optional
        Output folder (default: the study's ``[study] output``).
    workers : int, optional
        Local simulation threads (default: ``[execution] workers``, else all cores).
    executor : {"local", "dask"}, optional
        What runs the simulations (default: ``[execution] executor``).
    scheduler : str, optional
        Dask scheduler address (default: ``[execution] scheduler``).
    progress : callable, optional
        Called with a :class:`~doe.summary.ProgressEvent` after each committed chunk.
    batch_size : int, optional
        Runs per committed chunk (default: ``[execution] batch_size``, else chosen
        by the executor).
    backend : sim_backend.model.Model, optional
        Default: the registry's model for ``[study] model``.
    then : callable, optional
        Called with the campaign's summary while the folder is still locked, and
        its result returned: :func:`doe.pipeline.run_study` builds the report
        there, so no second ``doe run`` can change the folder under it.
    draw_maps : callable, optional
        ``draw_maps(analysis, folder) -> list of Path``: draws the workspace maps
        when the workspace analysis is made (given by :func:`doe.pipeline.run_study`).
    force : bool
        Write into a non-empty folder that is not a hobm-doe folder, beside its
        files, none of which is replaced or deleted (``--force``;
        :func:`doe.folder.claim.claim_folder`).
    svg : bool, optional
        Draw SVG copies of the workspace maps beside their PNGs (``--svg``);
        default: the study's ``[report] svg``. Maps' SVGs not asked for are removed.

    Returns
    -------
    RunSummary

    Raises
    ------
    HobmError
        Any user mistake, before the output folder is created; StoreError when
        another run holds the folder; OutputError for a link inside the folder
        or a folder that is not a hobm-doe folder (without ``force``).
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
        claim_folder(out, force=force)
        with ResultStore(out) as store:
            open_session(out)
            sim = SimulationService.for_plan(plan, store, exe, batch_size or ex.batch_size, progress)
            summary = campaign(plan, sim, out, clock, draw_maps, svg=svg)
            summary = then(summary) if then is not None else summary
        release_folder(out)  # everything written is recorded: a session that ended
        return summary
    finally:
        exe.close()


def campaign(plan: Plan, sim: SimulationService, out: Path, clock: Timings,
             draw_maps: Callable[[Any, Path], Sequence[Path]] | None = None, svg: bool | None = None) -> RunSummary:
    """The steps of ``plan``'s study in ``out`` (its store open in ``sim``), then ``timings.json``.

    ``svg``: draw the maps' SVGs too (None: as the study's ``[report] svg`` says).
    """
    study = plan.study
    svg = study.report.svg if svg is None else bool(svg)  # resolved once: the carried maps and the steps agree
    study_hash = study.hash(plan.fingerprint)
    points = plan.points
    keys = sim.keys(points)
    # no file of another study survives this run, even if it stops half-way; a trace
    # stays while it belongs to the same run (its key), whatever study wrote it
    man = Manifest(out, study=study_hash)
    # files kept across studies while what they are made from is the same: a trace
    # (its run), the workspace analysis and its maps (the task geometry and the seed)
    carry = ({f"traces/{i}.csv": k for i, k in enumerate(keys, 1)} if study.analysis.traces else {})
    ws_key = plan.keys.get("workspace")
    if ws_key is not None:
        # (an SVG no longer asked for is not carried: it goes with what this run does not keep)
        carry.update({n: ws_key for n in ("workspace/workspace.json", *map_files(svg))})
    man.remove_foreign(study_hash, keys=carry)
    man.save()

    ctx = CampaignContext(out, man, clock, study_hash, plan=plan, sim=sim, points=points, keys=keys,
                          draw_maps=draw_maps, svg=svg)
    run_steps(CAMPAIGN_STEPS, ctx)

    clock.notes.extend(sim.store.warnings)  # stored rows that could not be trusted were simulated again
    # what this run neither made nor kept goes (a surrogate after `fit = false`, traces of runs
    # no longer in the design, maps of an analysis made again without drawing them)
    man.remove_stale(patterns=CAMPAIGN_OUTPUTS)
    clock.simulation = sim.simulation_seconds
    clock.counts = {
        "runs_total": len(points),
        "runs_simulated": sim.runs_simulated,
        "steps_simulated": sim.steps_simulated,
        "runs_failed": ctx.failed,
        "workers": sim.executor.workers,
        "executor": sim.executor.name,
        "seed": study.seed,
        "study_hash": study_hash,
    }
    ctx.record(clock.write(out))
    man.save()
    return RunSummary(out, len(points), sim.runs_simulated, ctx.failed, clock.to_dict(), ctx.files,
                      ctx.surrogate, ctx.workspace, clock, ctx.fit_error, ws_key)
