"""``doe run``: the campaign, then the workspace maps and the report.

:func:`run_study` composes :func:`doe.runner.run_campaign` (simulations,
tables, surrogate, ``workspace.json``) with the drawing of the workspace maps
and :func:`doe.report.build_report`, so that the campaign engine never imports
the report. ``timings.json`` ends up as before: written before the report, so
that the report shows this invocation's phases, and again after it with the
report's own seconds.

Nothing is drawn again that is current (:mod:`doe.cache`): the maps are kept
while the workspace analysis' key (the task geometry and the seed) is the one
they were drawn from, and the report and its figures while every file they are
made from (the folder's tables, surrogate, traces, maps and study, not
``timings.json``) and the report's code are unchanged. A rerun that changes
nothing therefore draws nothing; the report then shows the timings of the
invocation that rendered it.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

from doe import cache
from doe.errors import loaded_user_errors
from doe.runner import MAPS, RunSummary, run_campaign

#: files of a results folder the report is not made from (written after it, or internal)
_NOT_REPORT_INPUTS = {"report.html", "timings.json", "runs.sqlite", "runs.lock", cache.LEDGER_NAME}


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
    clock, files = s.clock, list(s.files)
    ledger = cache.Ledger(s.out)
    if s.workspace_key is not None:
        t = time.perf_counter()
        if s.workspace is None:  # the campaign found workspace.json and the maps current
            clock.notes.append("workspace maps kept: same task geometry")
        else:
            from doe.report.fig_workspace import write_workspace_maps

            ledger.forget(MAPS)
            maps = write_workspace_maps(s.workspace, s.out / "workspace")
            files.extend(maps)
            ledger.record(MAPS, s.workspace_key, maps)
        clock.phases["workspace"] = clock.phases.get("workspace", 0.0) + time.perf_counter() - t
        clock.write(s.out)  # the report shows this invocation's phases (all but its own)

    t = time.perf_counter()
    rkey = report_key(s.out)
    if ledger.fresh("report", rkey):
        clock.notes.append("report.html kept: made from these same files")
    else:
        from doe.report import build_report

        ledger.forget("report")
        try:
            written = build_report(s.out)
        except loaded_user_errors() as exc:
            # the campaign's results are safe on disk; say why the report is missing, and
            # do not leave the report of an earlier version of the folder looking current
            clock.notes.append(f"report failed: {exc}")
            (s.out / "report.html").unlink(missing_ok=True)
        else:
            if isinstance(written, (str, Path)):
                files.append(Path(written))
                figs = sorted((s.out / "figures").glob("*.*")) if (s.out / "figures").is_dir() else []
                ledger.record("report", rkey, [Path(written), *figs])
    clock.phases["report"] = time.perf_counter() - t
    clock.write(s.out)
    return dataclasses.replace(s, timings=clock.to_dict(), files=files)


def report_key(folder) -> str:
    """Content key of ``folder``'s report: every file it may read, and the report's code.

    All files of the folder count (traces, maps, tables, ``study.json``...)
    except the report's own outputs (``report.html``, ``figures/``) and what
    changes on every invocation or is internal (``timings.json``, the store, the
    ledger).
    """
    folder = Path(folder)
    inputs = []
    for p in sorted(folder.rglob("*")):
        rel = p.relative_to(folder)
        if not p.is_file() or rel.parts[0] == "figures" or str(rel) in _NOT_REPORT_INPUTS \
                or p.name.endswith(".tmp") or p.name.startswith("runs.sqlite"):  # incl. -wal, -journal
            continue
        inputs.append((str(rel), p))
    return cache.key("report", inputs, cache.code_digest("doe.report", "surrogate"))

