"""``doe run``: the campaign, then the workspace maps and the report.

:func:`run_study` composes :func:`doe.runner.run_campaign` (simulations,
tables, surrogate, ``workspace.json``) with the drawing of the workspace maps
and :func:`doe.report.build_report`, so that the campaign engine never imports
the report. ``timings.json`` ends up as before: written before the report, so
that the report shows this invocation's phases, and again after it with the
report's own seconds.

Nothing is drawn again that is current (``manifest.json``,
:class:`doe.outputs.Manifest`): the maps are kept while the workspace
analysis' key (the task geometry and the seed) is the one they were drawn
from, and the report while every file it is made from
(:func:`doe.outputs.report_key`: the folder's tables, surrogate, traces, maps
and study, not ``timings.json``) and the code are unchanged and its figures are
as written. A report built again draws only the figures whose own inputs
changed (:func:`doe.report.build.figure_key`). A rerun that
changes nothing therefore draws nothing; the report then shows the timings of
the invocation that rendered it. Before any of that, :mod:`doe.rerun` checks
the run record the last complete run left in ``manifest.json``: when the study
file, the code, the library versions and every file of the folder are as they
were, the run only writes its ``timings.json``, without importing the model,
numpy, pandas, the surrogate or matplotlib.
"""

from __future__ import annotations

import dataclasses
import fnmatch
import functools
import time
from pathlib import Path

from doe.errors import loaded_user_errors
from doe.summary import RunSummary


def run_study(study, out=None, workers: int | None = None, executor: str | None = None,
              scheduler: str | None = None, progress=None, batch_size: int | None = None,
              backend=None) -> RunSummary:
    """Run a whole study: campaign, workspace maps and report (what ``doe run`` does).

    The parameters are :func:`doe.runner.run_campaign`'s. A report that cannot
    be built leaves the campaign's results on disk and a note in ``timings.json``.

    Returns
    -------
    RunSummary
        With ``timings`` the final ``timings.json`` and ``files`` every file written.
    """
    t_start = time.perf_counter()
    pr = None
    if backend is None:
        from doe import rerun

        pr = rerun.probe(study, out, workers, executor, scheduler, batch_size)
        done = rerun.reuse(pr, t_start) if pr is not None else None
        if done is not None:
            return done  # nothing to do: not even numpy is imported (doe.rerun)
    from doe.runner import run_campaign

    return run_campaign(study, out=out, workers=workers, executor=executor, scheduler=scheduler,
                        progress=progress, batch_size=batch_size, backend=backend,
                        then=functools.partial(_maps_and_report, probe=pr))


def _maps_and_report(s: RunSummary, probe=None) -> RunSummary:
    """The workspace maps and the report of a finished campaign (its folder still locked)."""
    from doe.outputs import REPORT_OUTPUTS, Manifest, report_key

    clock, files = s.clock, list(s.files)
    study_hash = clock.counts.get("study_hash")
    man = Manifest(s.out, study=study_hash)  # what is drawn here is keyed to what it is drawn from
    if s.workspace is not None:
        from doe.report.fig_workspace import write_workspace_maps

        t = time.perf_counter()
        maps = write_workspace_maps(s.workspace, s.out / "workspace")
        files.extend(maps)
        for p in maps:
            man.record(Path(p).relative_to(s.out).as_posix(), s.workspace_key)
        clock.phases["workspace"] = clock.phases.get("workspace", 0.0) + time.perf_counter() - t
        clock.write(s.out)  # the report shows this invocation's phases (all but its own)
    man.save()

    t = time.perf_counter()
    rkey = report_key(s.out)
    # figures are keyed by what each is drawn from (doe.report.build.figure_key): the report is
    # kept while it is current and every figure it was built with is as written
    figures = [n for n in man.entries if fnmatch.fnmatchcase(n, "figures/*")]
    if man.all_fresh(["report.html"], rkey) and all(man.claim(n, man.key(n)) for n in figures):
        clock.notes.append("report.html kept: made from these same files")
    else:
        from doe.report import build_report

        try:
            written = build_report(s.out, key=rkey)
        except loaded_user_errors() as exc:
            # the campaign's results are safe on disk; say why the report is missing, and
            # leave no report of an earlier version of the folder looking current
            clock.notes.append(f"report failed: {exc}")
            man = Manifest(s.out, study=study_hash)
            man.remove_stale(keep=(), patterns=REPORT_OUTPUTS)
        else:
            if isinstance(written, (str, Path)):
                files.append(Path(written))
    clock.phases["report"] = time.perf_counter() - t
    clock.write(s.out)
    man.record("timings.json", study_hash)
    man.save()
    answer = None
    if s.fit_error is None:
        from doe.answer import headline_answer

        answer = headline_answer(s.out)
    if s.fit_error is None and not any(n.startswith("report failed") for n in clock.notes):
        from doe import rerun

        # the next doe run may have nothing to do
        rerun.record(probe, man, clock.counts, s.workspace_key, answer)
    return dataclasses.replace(s, timings=clock.to_dict(), files=files, answer=answer)
