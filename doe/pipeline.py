"""``doe run``: the campaign, then the workspace maps and the report.

:func:`run_study` composes :func:`doe.runner.run_campaign` (simulations,
tables, surrogate, ``workspace.json``) with the drawing of the workspace maps
and :func:`doe.report.build_report`, so that the campaign engine never imports
the report. ``timings.json`` ends up as before: written before the report, so
that the report shows this invocation's phases, and again after it with the
report's own seconds.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

from doe.errors import USER_ERRORS
from doe.runner import RunSummary, run_campaign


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
    return run_campaign(study, out=out, workers=workers, executor=executor, scheduler=scheduler,
                        progress=progress, batch_size=batch_size, backend=backend, then=_maps_and_report)


def _maps_and_report(s: RunSummary) -> RunSummary:
    """The workspace maps and the report of a finished campaign (its folder still locked)."""
    from doe.outputs import Manifest

    clock, files = s.clock, list(s.files)
    study_hash = clock.counts.get("study_hash")
    man = Manifest(s.out, study=study_hash)  # what is drawn here is keyed to the study
    if s.workspace is not None:
        from doe.report.fig_workspace import write_workspace_maps

        t = time.perf_counter()
        maps = write_workspace_maps(s.workspace, s.out / "workspace")
        files.extend(maps)
        for p in maps:
            man.record(Path(p).relative_to(s.out).as_posix(), study_hash)
        clock.phases["workspace"] = clock.phases.get("workspace", 0.0) + time.perf_counter() - t
        clock.write(s.out)  # the report shows this invocation's phases (all but its own)

    t = time.perf_counter()
    from doe.report import build_report

    try:
        written = build_report(s.out)
    except USER_ERRORS as exc:
        # the campaign's results are safe on disk; say why the report is missing
        clock.notes.append(f"report failed: {exc}")
    else:
        if isinstance(written, (str, Path)):
            files.append(Path(written))
    clock.phases["report"] = time.perf_counter() - t
    clock.write(s.out)
    man.record("timings.json", study_hash)
    man.save()
    return dataclasses.replace(s, timings=clock.to_dict(), files=files)
