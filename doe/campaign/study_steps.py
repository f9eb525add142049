"""The steps of a study's campaign, in order (:data:`CAMPAIGN_STEPS`), and what they share.

==================  =========================================  ==============================================
step                reads (its key)                            writes
==================  =========================================  ==============================================
``design``          the design table, factors, seed, code      ``design.csv`` (always written)
``study_record``    the study (always written)                 ``study.json``
``design_runs``     the store (always run)                     ``results.csv``, ``traces/``
``validation``      the store; its points: the factors' ranges ``validation.csv``
                    and their number, the seed, the code
``fit``             the study hash, ``results.csv``,           ``surrogate.json``, ``limit_check.csv`` or the
                    ``validation.csv``, the code               refinement's tables, ``surrogate_<r>.json``
``comparisons``     the limit grid, the study hash, the code    ``proxy_limits.csv``, ``limit_trace.csv`` (what
                                                               the model's report sections declare)
``nominal_outputs`` the fixed parameters (always run)          what the model writes (``torques.csv``...)
``workspace``       the task geometry, the seed, the code      ``workspace/workspace.json`` and its maps
==================  =========================================  ==============================================

Each step's runs come from the :class:`~doe.campaign.simulation.SimulationService`
(:attr:`CampaignContext.sim`). Adding a phase is adding one :class:`~doe.campaign.steps.Step`
to :data:`CAMPAIGN_STEPS`: its key says what it reads, its ``writes`` what
:func:`~doe.campaign.steps.run_steps` keeps while current.

The verification of the refined limit at fresh points (``verify.csv``) is part of
the ``fit`` step, not a step of its own: a draw that fails joins the refinement's
checks and the refinement goes on (:func:`doe.refine_verify.run_refinement`), so the two
read and write together and are kept or remade together (``_fit_writes``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import pandas as pd

from doe.campaign import comparisons
from doe.campaign.plan import Plan, package_version
from doe.campaign.simulation import ChunkCallback, SimulationService
from doe.campaign.steps import Context, Step
from doe.campaign.tables import events_table, natural_from_table, results_table, results_table_from_store
from doe.design import validation_points
from doe.folder.atomic import safe_child, stage_files, write_csv, write_json
from doe.folder.keys import code_version, content_key
from doe.summary import PhaseProgress

#: the workspace maps drawn from the analysis, keyed as ``workspace.json``: their PNGs (what the report
#: embeds); :func:`map_files` adds their SVGs when asked
MAP_FILES = tuple(f"workspace/{n}.png" for n in ("workspace_top", "workspace_side"))


def map_files(svg: bool) -> tuple[str, ...]:
    """The workspace maps a run draws: :data:`MAP_FILES`, and their SVGs if ``svg``."""
    return MAP_FILES + (tuple(n[:-len(".png")] + ".svg" for n in MAP_FILES) if svg else ())


@dataclass
class CampaignContext(Context):
    """What the steps of a campaign share (besides :class:`~doe.campaign.steps.Context`'s).

    Attributes
    ----------
    plan : Plan
    sim : SimulationService
    points, keys : list
        The design runs as model parameters, and their store keys.
    draw_maps : callable or None
        ``draw_maps(analysis, folder) -> list of Path``: draws the workspace
        maps (given by :func:`doe.pipeline.run_study`: the campaign imports no
        report code); None: no maps are drawn.
    results, validation : DataFrame or None
        ``results.csv`` and ``validation.csv`` as written.
    failed : list of dict
        ``{"run_id", "reason"}`` of each failed design run.
    surrogate : object or None
        The surrogate of ``surrogate.json`` when the fit ran (None when kept).
    fit_error : str or None
        Why no surrogate could be fitted.
    workspace : object or None
        The workspace analysis when it was made (None when kept).

    :attr:`svg` is resolved here (the study's ``[report] svg`` unless ``--svg``
    asked): :attr:`wants_svg`.
    """

    plan: Plan | None = None
    sim: SimulationService | None = None
    points: list = field(default_factory=list)
    keys: list = field(default_factory=list)
    draw_maps: Callable[[Any, Path], Sequence[Path]] | None = None
    results: pd.DataFrame | None = None
    validation: pd.DataFrame | None = None
    failed: list = field(default_factory=list)
    surrogate: Any = None
    fit_error: str | None = None
    workspace: Any = None
    #: the process drawing the workspace into the user's cache beside the fit (:func:`_start_workspace`)
    warmer: Any = None

    @property
    def study(self):
        return self.plan.study

    @property
    def wants_svg(self) -> bool:
        """Whether SVG copies of the maps are drawn (``--svg``, else the study's ``[report] svg``)."""
        return self.study.report.svg if self.svg is None else bool(self.svg)


# -- design -------------------------------------------------------------------

def _write_design(ctx: CampaignContext, key) -> list[Path]:
    return [ctx.plan.write_design(ctx.out)]


def _write_study_record(ctx: CampaignContext, key) -> list[Path]:
    from doe.versions import software_versions

    plan = ctx.plan
    info = {"study": ctx.study.to_dict(), "fingerprint": plan.fingerprint, "study_hash": ctx.study_hash,
            "versions": software_versions(),  # what the report's conditions block names
            # what the model declares (defaults, report sections): the report reads it here
            "model": plan.backend.declarations()}
    return [write_json(info, ctx.out / "study.json")]


# -- design runs ----------------------------------------------------------------

def _trace_writer(ctx: CampaignContext, tdir: Path, ids_by_key: dict) -> ChunkCallback:
    """The ``on_chunk`` callback writing each run's trace (under every run id sharing its point)."""
    man, keys = ctx.manifest, ctx.keys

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

    return on_chunk


def _run_design(ctx: CampaignContext, key) -> list[Path]:
    plan, study, man = ctx.plan, ctx.study, ctx.manifest
    factors, keys, points = study.factors, ctx.keys, ctx.points
    files = []
    run_ids = list(range(1, len(points) + 1))
    force = on_chunk = None
    if study.analysis.traces:
        tdir = ctx.out / "traces"
        tdir.mkdir(exist_ok=True)
        # a run needs simulating again if any run id sharing its point lacks its trace
        ids_by_key: dict[str, list[int]] = {}
        for rid, k in zip(run_ids, keys):
            ids_by_key.setdefault(k, []).append(rid)
        missing = {k for k, ids in ids_by_key.items()
                   if not all(man.is_fresh(f"traces/{i}.csv", k) for i in ids)}
        force = [k in missing for k in keys]
        on_chunk = _trace_writer(ctx, tdir, ids_by_key)

    # the design's runs are read back a slice at a time, never all held at once (10^5 runs)
    ctx.sim.ensure(points, "design", force=force, on_chunk=on_chunk, keep=False)
    if study.analysis.traces and "events" in plan.backend.capabilities:
        files.append(write_csv(events_table(plan.backend, plan.prepared, points, run_ids), tdir / "events.csv"))
    results = results_table_from_store(plan.natural, factors, study.responses, keys,
                                       lambda part: ctx.sim.store.get_many(part, require=ctx.sim.require))
    if "block" in plan.table.columns:  # a blocked design: the fit's block column
        results.insert(1 + len(factors), "block", plan.table["block"].to_numpy())
    if "augment" in plan.table.columns:  # doe augment: what added each run (doe.augment)
        results["augment"] = plan.table["augment"].to_numpy()
    files.append(write_csv(results, ctx.out / "results.csv"))
    ctx.results = results
    ctx.failed = [{"run_id": int(r.run_id), "reason": r.reason}
                  for r in results.itertuples() if r.status != "done"]
    return files


# -- validation -----------------------------------------------------------------

def _validation_key(ctx: CampaignContext) -> str:
    # the seeded validation points depend on the factors' ranges, their number and the seed
    study = ctx.study
    return content_key("validation_points", study.to_dict()["factors"], study.analysis.validation_runs,
                       study.seed, code_version(), package_version("pyDOE3"))


def _run_validation(ctx: CampaignContext, key) -> list[Path]:
    study, factors = ctx.study, ctx.study.factors
    from doe.design import points_for_model

    vnat = (natural_from_table(ctx.out / "validation.csv", factors)
            if ctx.manifest.is_fresh("validation.csv", key) else None)
    if vnat is None:
        vnat = validation_points(factors, study.analysis.validation_runs, study.seed)
    vpoints = points_for_model(vnat, factors)
    vstored = ctx.sim.ensure(vpoints, "validation")
    ctx.validation = results_table(vnat, factors, study.responses, ctx.sim.keys(vpoints), vstored)
    return [write_csv(ctx.validation, ctx.out / "validation.csv")]


# -- fit ------------------------------------------------------------------------

def _fit_key(ctx: CampaignContext) -> str | None:
    if not ctx.study.analysis.fit:
        return None
    # made from the tables and everything else the study hash covers (the limit checks' and
    # refinement's runs too: the model's fingerprint is in it), and the code
    return content_key("fit", ctx.study_hash, ctx.out / "results.csv",
                       ctx.out / "validation.csv" if ctx.validation is not None else None, code_version())


def _fit_writes(ctx: CampaignContext) -> list[str]:
    study = ctx.study
    return (["surrogate.json"] + (["limit_check.csv"] if study.analysis.limit_checks else [])
            + (["refine.csv", "limits.csv", "verify.csv", "verify_jumps.csv", "surrogate_quadratic.json"]
               if study.refine is not None else []))


def _fit_kept(ctx: CampaignContext, names) -> str:
    refine = ctx.study.refine is not None
    return (f"{' and '.join(n for n in names if n in ('surrogate.json', 'limit_check.csv'))}"
            f"{' (and the refinement)' if refine else ''} kept: made from these same tables")


def _run_fit(ctx: CampaignContext, key) -> list[Path]:
    if not ctx.study.analysis.fit:
        ctx.clock.notes.append("fit skipped ([analysis] fit = false)")
        return []
    from doe.campaign.fit import fit_all
    from surrogate.errors import SurrogateError

    try:
        ctx.surrogate, files = fit_all(ctx.plan, ctx.sim, ctx.results, ctx.validation, ctx.study_hash,
                                       ctx.out, ctx.clock.notes, ctx.clock.phases)
    except SurrogateError as exc:
        # the runs and their reasons are on disk; the report shows them, the command fails
        ctx.fit_error = f"fit impossible: {exc}"
        ctx.clock.notes.append(ctx.fit_error)
        return []
    return files


def _fit_subphases(ctx: CampaignContext) -> tuple[str, ...]:
    if not ctx.study.analysis.fit:
        return ()
    return ("limit_check",) + (("refine",) if ctx.study.refine is not None else ())


# -- model outputs --------------------------------------------------------------

def _run_nominal_outputs(ctx: CampaignContext, key) -> list[Path]:
    plan = ctx.plan
    with stage_files(ctx.out) as staged:  # the model writes plain files: rename them in whole
        staged.extend(plan.backend.write_nominal_outputs(plan.prepared, staged.folder) or ())
    return list(staged.final)


def _workspace_writes(ctx: CampaignContext) -> tuple[str, ...]:
    # kept only with the maps drawn from it
    return ("workspace/workspace.json", *map_files(ctx.wants_svg))


def _start_workspace(ctx: CampaignContext, key) -> list[Path]:
    """Start the workspace analysis and its maps in the user's cache, beside the fit that keeps one core busy.

    Only when the workspace step will not be kept (:func:`doe.campaign.workspace.start_cache_warmer`).
    """
    from doe.campaign.workspace import start_cache_warmer

    current = ctx.plan.keys.get("workspace")  # the workspace step's key (this step has none of its own)
    if ctx.draw_maps is not None and not all(ctx.manifest.is_current(n, current) for n in _workspace_writes(ctx)):
        ctx.warmer = start_cache_warmer(ctx.plan.task, seed=ctx.study.seed, margins=ctx.plan.margins,
                                        svg=ctx.wants_svg, draw_maps=ctx.draw_maps)
    return []


def _run_workspace(ctx: CampaignContext, key) -> list[Path]:
    from doe.campaign.workspace import (analyse_workspace_cached, cache_key, cached_maps, drawing, join_cache_warmer,
                                        maps_key, write_workspace_json)
    from doe.folder.cache import cache_root

    warmed = join_cache_warmer(ctx.warmer)  # what it put in the cache is read below
    ctx.warmer = None
    if warmed:
        ctx.clock.notes.append("workspace analysis and maps made beside the fit, in a second process, "
                               f"and read from the cache ({cache_root()})")
    plan = ctx.plan
    maps = 1 if ctx.draw_maps is not None else 0  # drawing the maps: one step after the analysis'
    bar = PhaseProgress(ctx.sim.progress if ctx.sim is not None else None, "workspace", 0)
    # the path check's margins are the analysis' (same task, default thresholds); the same geometry
    # analysed for any folder or study before is read from the user's cache (doe.campaign.workspace)
    ctx.workspace, cached = analyse_workspace_cached(plan.task, seed=ctx.study.seed, margins=plan.margins,
                                                     progress=lambda done, total: bar.at(done, total + maps))
    if cached and not warmed:
        ctx.clock.notes.append(f"workspace analysis read from the cache ({cache_root()}): same task geometry")
    files = [write_workspace_json(ctx.workspace, ctx.out / "workspace")]
    if ctx.draw_maps is not None:
        # maps of the same analysis drawn for any folder before are copied from the user's cache
        key = maps_key(cache_key(plan.task, seed=ctx.study.seed), ctx.wants_svg)
        drawn, hit = cached_maps(key, ctx.out / "workspace",
                                 drawing(ctx.draw_maps, ctx.workspace, ctx.out / "workspace", ctx.wants_svg))
        files.extend(drawn)
        if hit and not warmed:
            ctx.clock.notes.append(f"workspace maps read from the cache ({cache_root()}): the same analysis")
        bar.step()
    return files


def _has_workspace(ctx: CampaignContext) -> bool:
    return ctx.plan.keys.get("workspace") is not None


WORKSPACE = Step("workspace", _run_workspace, key=lambda ctx: ctx.plan.keys.get("workspace"),
                 writes=_workspace_writes, when=_has_workspace,
                 kept=lambda ctx, names: "workspace/workspace.json and its maps kept: same task geometry",
                 phase="workspace")

#: the campaign of a study, in order (see the module docstring)
CAMPAIGN_STEPS: tuple[Step, ...] = (
    # written every time (the plan holds the design, read back when current): keyed by its key
    Step("design", _write_design, key=lambda ctx: ctx.plan.keys.get("design.csv"), phase="design"),
    Step("study_record", _write_study_record, phase="design"),
    Step("design_runs", _run_design, phase="simulate"),
    # held-out runs only serve to judge a surrogate
    Step("validation", _run_validation, key=_validation_key,
         when=lambda ctx: bool(ctx.study.analysis.validation_runs and ctx.study.analysis.fit), phase="simulate"),
    Step("workspace_start", _start_workspace, when=_has_workspace),
    Step("fit", _run_fit, key=_fit_key, writes=_fit_writes, kept=_fit_kept, phase="fit", subphases=_fit_subphases),
    # what the model's report sections ask the simulator for beside the limit (doe.campaign.comparisons)
    Step("comparisons", comparisons.run, key=comparisons.key, writes=comparisons.writes, when=comparisons.applies,
         kept=lambda ctx, names: f"{' and '.join(names)} kept: same limit grid and model", phase="comparisons"),
    Step("nominal_outputs", _run_nominal_outputs,
         when=lambda ctx: "nominal_outputs" in ctx.plan.backend.capabilities),
    WORKSPACE,
)
