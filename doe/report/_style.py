"""Figure conventions shared by every report figure.

Figures are plain :class:`matplotlib.figure.Figure` objects drawn on an Agg
canvas: no pyplot, so nothing here touches matplotlib's global figure manager
and the library stays usable from any backend or thread.
"""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

import matplotlib
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

#: A4 text width is about 6.3 in; figures are drawn at that width so that their
#: 8-9 pt lettering stays readable when printed.
A4_WIDTH_IN = 6.5

#: rc settings applied only while a report figure is drawn (rc_context restores them).
RC = {
    "font.size": 9,
    "axes.titlesize": 9.5,
    "axes.labelsize": 9,
    "legend.fontsize": 8,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.5,
    "lines.linewidth": 1.4,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "svg.fonttype": "none",
    # text is drawn as given: a "$" in a unit or a name from a study never starts
    # mathtext (which could fail to parse); a figure that wants mathtext asks for it
    # per text (parse_math=True)
    "text.parse_math": False,
    "savefig.dpi": 150,
    "hatch.color": "0.25",
    "hatch.linewidth": 0.6,
}

#: colour of the analysis target (e.g. 120 N) wherever it is drawn
TARGET_COLOR = "#c0392b"
#: fill of infeasible regions (response above the target)
INFEASIBLE_COLOR = "0.55"


@contextlib.contextmanager
def style():
    """Apply the report's rc settings for the duration of a ``with`` block."""
    with matplotlib.rc_context(RC):
        yield


def new_figure(width: float = A4_WIDTH_IN, height: float = 4.0) -> Figure:
    """A figure on an Agg canvas with constrained layout, size in inches."""
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


#: callables ``hook(fig, name)`` that :func:`save` calls on every figure before writing it
#: (the report tests check each figure with :func:`doe.report.figcheck.clipped_texts`)
SAVE_HOOKS: list = []


def save(fig: Figure, folder: Path, name: str) -> bytes:
    """Write ``folder/name.png`` and ``folder/name.svg``; return the PNG bytes.

    The PNG bytes are what the HTML report embeds, so the file on disk and the
    picture in the report are the same rendering. Each of :data:`SAVE_HOOKS`
    sees the figure first.
    """
    from doe.outputs import safe_child, write_bytes_atomic

    for hook in SAVE_HOOKS:
        hook(fig, name)

    if not isinstance(fig.canvas, FigureCanvasAgg):
        FigureCanvasAgg(fig)
    buf, svg = io.BytesIO(), io.BytesIO()
    with style():
        fig.savefig(buf, format="png", dpi=RC["savefig.dpi"])
        png = buf.getvalue()
        fig.savefig(svg, format="svg")
    # the name may come from user text (factor names): one safe file name inside `folder`
    write_bytes_atomic(safe_child(folder, name, ".png"), png)
    write_bytes_atomic(safe_child(folder, name, ".svg"), svg.getvalue())
    return png


def unit_label(name: str, unit: str | None) -> str:
    """Axis label ``name [unit]`` (no brackets for dimensionless or unknown units).

    ``name`` is shown by its display name (:func:`doe.report.labels.display`).
    """
    from doe.report.labels import display

    pretty = display(name)
    if unit and unit not in ("-", "1", ""):
        return f"{pretty} [{pretty_unit(unit)}]"
    return pretty


def pretty_unit(unit: str) -> str:
    """``N*m`` -> ``N·m``, ``m/s^2`` -> ``m/s²`` for display."""
    return unit.replace("*", "·").replace("^2", "²").replace("^3", "³")


def quantity(name: str, value: float, unit: str | None = "") -> str:
    """``name = value unit`` for labels, 4 significant digits, display units."""
    from doe.report.labels import display

    u = pretty_unit(unit) if unit and unit not in ("-", "1") else ""
    return f"{display(name)} = {value:.4g} {u}".strip()
