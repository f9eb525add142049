"""Render a finished results folder as one self-contained ``report.html``.

:func:`build_report` reads what ``doe run`` wrote (see ``docs/outputs.md``),
draws every figure with matplotlib on an Agg canvas, saves each as PNG and SVG
in ``figures/`` and embeds the PNGs in ``report.html``. It never simulates:
``doe report DIR`` works on any finished folder. Which sections appear follows
from the files present (``docs/report.md``).

The library never imports this package; only the CLI does.
"""

from __future__ import annotations

from pathlib import Path

from doe.report.inputs import ReportError, StudyFolder, load_folder

#: the small files of a folder the report is drawn from (part of its manifest key)
REPORT_INPUTS = ("study.json", "design.csv", "results.csv", "validation.csv", "limit_check.csv",
                 "surrogate.json", "torques.csv", "workspace/workspace.json")

__all__ = ["build_report", "ReportError", "StudyFolder", "load_folder"]


def build_report(folder) -> Path:
    """Write ``folder/report.html`` and ``folder/figures/*.png|svg``; return the HTML path.

    Parameters
    ----------
    folder : str or Path
        A results folder written by ``doe run``.

    Raises
    ------
    ReportError
        If the folder is missing, holds nothing to report, or a file a present
        section needs is missing or unreadable (the message names the file).
    """
    from doe.outputs import (REPORT_OUTPUTS, Manifest, code_version, content_key, safe_name,
                             write_text_atomic)
    from doe.report.build import render

    sf = load_folder(folder)
    drawn: list[str] = []
    html = render(sf, drawn)
    out = sf.path / "report.html"
    write_text_atomic(out, html)
    # key the report to what it was drawn from; figures no longer drawn (another
    # study's, or a section gone) are removed
    man = Manifest(sf.path, study=sf.study_hash)
    key = content_key(code_version(), *(sf.path / n for n in REPORT_INPUTS))
    for name in drawn:
        for ext in (".png", ".svg"):
            man.record(f"figures/{safe_name(name)}{ext}", key)
    man.record("report.html", key)
    man.remove_stale(patterns=REPORT_OUTPUTS)
    man.save()
    return out
