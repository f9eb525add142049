"""Render a finished results folder as one self-contained ``report.html``.

:func:`build_report` reads what ``doe run`` wrote (see ``docs/outputs.md``),
draws every figure with matplotlib on an Agg canvas, saves each as PNG in
``figures/`` (and as SVG too when asked: ``[report] svg``, ``--svg``) and embeds
the PNGs in ``report.html``. It never simulates:
``doe report DIR`` works on any finished folder. Which sections appear follows
from the files present (``docs/report.md``).

The library never imports this package; only the CLI does.
"""

from __future__ import annotations

from pathlib import Path

from doe.execution import one_blas_thread
from doe.report.inputs import ReportError, StudyFolder, load_folder

__all__ = ["build_report", "ReportError", "StudyFolder", "load_folder", "svg_requested"]


def svg_requested(folder) -> bool:
    """Whether the study of ``folder`` asks for SVG copies of the figures (``study.json``'s ``[report] svg``).

    Read without the report's libraries, for a caller deciding whether a
    report is current; a missing or unreadable ``study.json`` asks for none
    (the report itself refuses a malformed one, naming it).
    """
    import json

    try:
        info = json.loads((Path(folder) / "study.json").read_text(encoding="utf-8"))
        return info["study"]["report"]["svg"] is True
    except (OSError, ValueError, RecursionError, KeyError, TypeError):
        return False


@one_blas_thread()  # the surrogate's scans, as in the campaign (doe.execution.one_blas_thread)
def build_report(folder, key: str | None = None, progress=None, svg: bool | None = None) -> Path:
    """Write ``folder/report.html`` and ``folder/figures/*.png`` (and ``*.svg``); return the HTML path.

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
    svg : bool, optional
        Write an SVG copy of every figure beside its PNG; default: what the
        folder's study asks (:func:`svg_requested`). Without it, SVGs an earlier
        report wrote are removed: none is left looking current. A figure whose
        PNG is current but whose SVG is missing is drawn again for its SVG
        (the SVG keeps the layout the PNG's draw solves); its PNG file, the
        same bytes, is not rewritten.

    Raises
    ------
    ReportError
        If the folder is missing, holds nothing to report, or a file a present
        section needs is missing or unreadable (the message names the file).
    HobmError
        If ``$HOBM_DOE_FIGURE_WORKERS`` is malformed (before anything is read or written).
    """
    from doe.execution import figure_workers
    from doe.folder.atomic import safe_name, write_text_atomic
    from doe.folder.keys import report_key
    from doe.folder.manifest import Manifest, REPORT_OUTPUTS
    from doe.report._style import parallel_saves
    from doe.report.build import render

    figure_workers()  # a malformed count is refused before the folder is touched
    sf = load_folder(folder)
    svg = svg_requested(sf.path) if svg is None else bool(svg)
    exts = (".png", ".svg") if svg else (".png",)
    key = report_key(sf.path) if key is None else key
    man = Manifest(sf.path, study=sf.study_hash)

    def reuse(name: str, fkey: str) -> bytes | None:
        # a figure is kept while its files (the PNG, and the SVG when asked) are as written under
        # the key of what it is drawn from
        png, svg_name = (f"figures/{safe_name(name)}{ext}" for ext in (".png", ".svg"))
        if not man.is_fresh(png, fkey) or (svg and not man.is_fresh(svg_name, fkey)):
            return None
        try:
            return (sf.path / png).read_bytes()
        except OSError:
            return None

    drawn: list[str] = []
    keys: dict[str, str] = {}
    with parallel_saves():  # figures saved on every core while the next is drawn
        html = render(sf, drawn, reuse=reuse, keys=keys, progress=progress, svg=svg)
    out = sf.path / "report.html"
    write_text_atomic(out, html)
    # key the report to what it was drawn from and each figure to what it is drawn from (the
    # report's key for a figure that names none); figures no longer drawn (another study's, or
    # a section gone, an SVG no longer asked for) are removed
    for name in drawn:
        for ext in exts:
            man.record(f"figures/{safe_name(name)}{ext}", keys.get(name, key))
    man.record("report.html", key)
    man.remove_stale(patterns=REPORT_OUTPUTS)
    man.save()
    return out
