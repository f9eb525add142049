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


def build_report(folder, key: str | None = None, progress=None) -> Path:
    """Write ``folder/report.html`` and ``folder/figures/*.png|svg``; return the HTML path.

    Figures are saved in worker processes (one per core) while the next is
    drawn (:func:`doe.report._style.parallel_saves`); each file is written
    atomically under a safe name. ``manifest.json`` keys the report to
    :func:`doe.outputs.report_key` of the folder and each figure to what it is
    drawn from (:func:`doe.report.figure_keys.figure_key`: its group of files, its
    name and the code): a figure whose key is unchanged and whose files are as
    written is embedded from its PNG, not drawn again. Figures no longer drawn
    are removed.

    Parameters
    ----------
    folder : str or Path
        A results folder written by ``doe run``.
    key : str, optional
        The folder's :func:`doe.outputs.report_key`, if the caller computed it
        already (it must be computed before anything is drawn).
    progress : callable, optional
        Told a :class:`~doe.summary.ProgressEvent` of phase ``"report"`` as each part of the
        page is drawn (as ``doe run``'s simulations tell theirs).

    Raises
    ------
    ReportError
        If the folder is missing, holds nothing to report, or a file a present
        section needs is missing or unreadable (the message names the file).
    """
    from doe.folder.atomic import safe_name, write_text_atomic
    from doe.folder.keys import report_key
    from doe.folder.manifest import Manifest, REPORT_OUTPUTS
    from doe.report._style import parallel_saves
    from doe.report.build import render

    sf = load_folder(folder)
    key = report_key(sf.path) if key is None else key
    man = Manifest(sf.path, study=sf.study_hash)

    def reuse(name: str, fkey: str) -> bytes | None:
        # a figure is kept while both its files are as written under the key of what it is drawn from
        png, svg = (f"figures/{safe_name(name)}{ext}" for ext in (".png", ".svg"))
        if not (man.is_fresh(png, fkey) and man.is_fresh(svg, fkey)):
            return None
        try:
            return (sf.path / png).read_bytes()
        except OSError:
            return None

    drawn: list[str] = []
    keys: dict[str, str] = {}
    with parallel_saves():  # figures saved on every core while the next is drawn
        html = render(sf, drawn, reuse=reuse, keys=keys, progress=progress)
    out = sf.path / "report.html"
    write_text_atomic(out, html)
    # key the report to what it was drawn from and each figure to what it is drawn from (the
    # report's key for a figure that names none); figures no longer drawn (another study's, or
    # a section gone) are removed
    for name in drawn:
        for ext in (".png", ".svg"):
            man.record(f"figures/{safe_name(name)}{ext}", keys.get(name, key))
    man.record("report.html", key)
    man.remove_stale(patterns=REPORT_OUTPUTS)
    man.save()
    return out
