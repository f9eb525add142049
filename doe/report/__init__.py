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
    from doe.report._style import parallel_saves
    from doe.report.build import render

    sf = load_folder(folder)
    with parallel_saves():  # figures are saved on every core while the next is drawn
        html = render(sf)
    out = sf.path / "report.html"
    out.write_text(html, encoding="utf-8")
    return out
