"""Render a finished results folder as one self-contained ``report.html``.

:func:`build_report` reads what ``doe run`` wrote (see ``docs/outputs.md``),
draws every figure with matplotlib on an Agg canvas, saves each as PNG and SVG
in ``figures/`` and embeds the PNGs in ``report.html``. It never simulates:
``doe report DIR`` works on any finished folder. Which sections appear follows
from the files present (``docs/report.md``).

The library never imports this package; only the CLI does.
"""

from __future__ import annotations

import os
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
    from doe.report._style import parallel_saves, track_saves
    from doe.report.build import render

    sf = load_folder(folder)
    with track_saves() as saved, parallel_saves():  # figures saved on every core while the next is drawn
        html = render(sf)
    out = sf.path / "report.html"
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text(html, encoding="utf-8")
    os.replace(tmp, out)
    _remove_other_figures(sf.path / "figures", {name for _, name in saved})
    return out


def _remove_other_figures(figures: Path, names: set[str]) -> None:
    """Remove ``figures/*.png|svg`` this report did not draw (a study that changed shape)."""
    if not figures.is_dir():
        return
    for f in figures.iterdir():
        if f.is_file() and f.suffix in (".png", ".svg") and f.stem not in names:
            f.unlink()
