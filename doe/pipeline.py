"""``doe run``: the campaign, with the workspace maps, and then the report.

:func:`run_study` composes :func:`doe.campaign.run.run_campaign` (simulations,
tables, surrogate, ``workspace.json`` and its maps) with the report step
(:data:`REPORT_STEP`, run by the same loop as the campaign's,
:func:`doe.campaign.steps.run_steps`), so that the campaign engine never
imports the report. ``timings.json`` is written before the report, so that
the report shows this invocation's phases, and again after it with the
report's own seconds.

The report is kept while every file it is made from
(:func:`doe.folder.keys.report_key`: the folder's tables, surrogate,
traces, maps and study, not ``timings.json``) and the code are unchanged and
its figures are as written; built again, it draws only the figures whose own
inputs changed (:func:`doe.report.figure_keys.figure_key`). Before any of that,
:mod:`doe.rerun` checks the run record the last complete run left in
``manifest.json``: when the study file, the code, the library versions and
every file of the folder are as they were, the run only writes its
``timings.json``, without importing the model, numpy, pandas, the surrogate
or matplotlib.
"""

from __future__ import annotations

import dataclasses
import fnmatch
import functools
import time
from pathlib import Path

from doe.campaign.steps import Context, Step, run_steps
from doe.errors import loaded_user_errors
from doe.summary import RunSummary


def run_study(study, out=None, workers: int | None = None, executor: str | None = None,
              scheduler: str | None = None, progress=None, batch_size: int | None = None,
              backend=None, force: bool = False, report: bool = True,
              svg: bool | None = None) -> RunSummary:
    """Run a whole study: campaign, workspace maps and report (what ``doe run`` does).

    The parameters are :func:`doe.campaign.run.run_campaign`'s, and ``report``:
    ``False`` (``doe run --no-report``) draws no report; a report of the folder
    that is still current is kept, any other is removed, and ``doe report DIR``
    draws it later from the same files. ``svg`` asks for SVG copies of the maps
    and figures too (``--svg``; default: the study's ``[report] svg``). A report
    that cannot be built leaves the campaign's results on disk and a note in
    ``timings.json``.

    Returns
    -------
    RunSummary
        With ``timings`` the final ``timings.json`` and ``files`` every file written.

    Raises
    ------
    HobmError
        Among the campaign's errors: a malformed ``$HOBM_DOE_FIGURE_WORKERS`` (the report's and
        the workspace maps' savers), before anything is simulated or written.
    """
    from doe.execution import figure_workers

    t_start = time.perf_counter()
    figure_workers()  # refused now, not after the simulations (maps are drawn even without a report)
    pr = None
    if backend is None:
        from doe import rerun

        pr = rerun.probe(study, out, workers, executor, scheduler, batch_size, svg=svg)
        done = rerun.reuse(pr, t_start) if pr is not None else None
        if done is not None:
            return done  # nothing to do: not even numpy is imported (doe.rerun)
    from doe.campaign.run import run_campaign

    return run_campaign(study, out=out, workers=workers, executor=executor, scheduler=scheduler,
                        progress=progress, batch_size=batch_size, backend=backend,
                        then=functools.partial(finish_with_report, probe=pr, progress=progress,
                                               report=report, svg=svg),
                        draw_maps=draw_workspace_maps,
                        force=force, svg=svg)


def draw_workspace_maps(analysis, folder: Path, svg: bool = False) -> list:
    """The workspace maps of ``analysis`` in ``folder`` (what ``run_campaign(draw_maps=)`` calls)."""
    from doe.report.fig_workspace import write_workspace_maps

    return list(write_workspace_maps(analysis, folder, svg=svg))


def _wants_svg(ctx: Context) -> bool:
    if ctx.svg is not None:
        return bool(ctx.svg)
    from doe.report import svg_requested

    return svg_requested(ctx.out)


def _report_fresh(ctx: Context, names, key: str) -> bool:
    # figures are keyed by what each is drawn from (doe.report.figure_keys.figure_key): the report is
    # kept while it is current and every figure it was built with is as written, in the formats
    # asked for (an SVG not asked for, or one missing, builds it again)
    man = ctx.manifest
    figures = [n for n in man.entries if fnmatch.fnmatchcase(n, "figures/*")]
    pngs = {n[:-len(".png")] for n in figures if n.endswith(".png")}
    svgs = {n[:-len(".svg")] for n in figures if n.endswith(".svg")}
    if svgs != (pngs if _wants_svg(ctx) else set()):
        return False
    return man.all_fresh(names, key) and all(man.claim(n, man.key(n)) for n in figures)


def _build_report(ctx: Context, key: str) -> list:
    """Build the report; it records its own files (``doe report`` builds it the same way)."""
    from doe.folder.manifest import REPORT_OUTPUTS, Manifest
    from doe.report import build_report

    try:
        written = build_report(ctx.out, key=key, progress=ctx.progress, svg=ctx.svg)
    except loaded_user_errors() as exc:
        # the campaign's results are safe on disk; say why the report is missing, and
        # leave no report of an earlier version of the folder looking current
        ctx.clock.notes.append(f"report failed: {exc}")
        ctx.manifest = Manifest(ctx.out, study=ctx.study_hash)
        ctx.manifest.remove_stale(keep=(), patterns=REPORT_OUTPUTS)
    else:
        if isinstance(written, (str, Path)):
            ctx.files.append(Path(written))
    return []


def _report_key(ctx: Context) -> str:
    from doe.folder.keys import report_key

    return report_key(ctx.out)


#: the report of a finished campaign
REPORT_STEP = Step("report", _build_report, key=_report_key, writes=lambda ctx: ["report.html"],
                   fresh=_report_fresh, kept=lambda ctx, names: "report.html kept: made from these same files",
                   phase="report")


def _without_report(ctx: Context) -> bool:
    """``doe run --no-report``: keep a report that is current, remove any other; whether one is current."""
    from doe.campaign.steps import is_kept
    from doe.folder.manifest import REPORT_OUTPUTS

    kept, names = is_kept(REPORT_STEP, ctx, _report_key(ctx))
    if kept:
        ctx.clock.notes.append(REPORT_STEP.kept(ctx, names))  # what a full run says of a kept report
        return True
    # a report of earlier files must not look like this folder's
    ctx.manifest.remove_stale(keep=(), patterns=REPORT_OUTPUTS)
    ctx.clock.notes.append(f"no report drawn (--no-report): `doe report {ctx.out}` draws it")
    return False


def finish_with_report(s: RunSummary, probe=None, progress=None, report: bool = True,
                       svg: bool | None = None) -> RunSummary:
    """The report of a finished campaign (its folder still locked), then the run record (``run_campaign(then=)``).

    ``progress`` is the campaign's progress callback: the report tells it its sections drawn;
    ``svg`` asks for the figures' SVGs (None: as the study's ``[report] svg`` says).
    With ``report=False`` no report is drawn (:func:`run_study`), and unless the folder's
    report is current no run record is left: the next ``doe run`` must draw it.
    """
    from doe.folder.manifest import Manifest

    clock = s.clock
    study_hash = clock.counts.get("study_hash")
    ctx = Context(s.out, Manifest(s.out, study=study_hash), clock, study_hash, files=list(s.files),
                  progress=progress, svg=svg)
    complete = True
    if report:
        run_steps([REPORT_STEP], ctx)
    else:
        complete = _without_report(ctx)
    man = ctx.manifest
    clock.write(s.out)
    man.record("timings.json", study_hash)
    man.save()
    answer = None
    if s.fit_error is None:
        from doe.answer import headline_answer

        answer = headline_answer(s.out)
    if complete and s.fit_error is None and not any(n.startswith("report failed") for n in clock.notes):
        from doe import rerun

        # the next doe run may have nothing to do
        rerun.record(probe, man, clock.counts, s.workspace_key, answer)
    return dataclasses.replace(s, timings=clock.to_dict(), files=ctx.files, answer=answer)
