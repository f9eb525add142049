"""Checks of a drawn figure for defects a reader would see: text cut off at the canvas edge.

:func:`clipped_texts` lays the figure out as saving does and compares the
window extent (matplotlib's tight bounding box, in pixels) of every text that
is drawn (titles, axis and colour-bar labels, tick labels inside the view,
legend entries, contour labels, figure texts) with the canvas.
"""

from __future__ import annotations

from matplotlib.figure import Figure
from matplotlib.text import Text

#: pixels a text may overhang the canvas (antialiasing, rounding of the layout)
TOLERANCE_PX = 1.0


def _drawn_tick_labels(fig: Figure) -> tuple[set[int], list[Text]]:
    """(ids of every tick label, the tick labels actually drawn: ticks inside the view interval)."""
    every: set[int] = set()
    drawn: list[Text] = []
    for ax in fig.get_axes():
        for axis in ax._axis_map.values() if hasattr(ax, "_axis_map") else (ax.xaxis, ax.yaxis):
            lo, hi = sorted(axis.get_view_interval())
            eps = 1e-6 * (hi - lo)  # ticks on the limits are drawn; the span may be tiny (round-off)
            for ticks, locs in ((axis.get_major_ticks(), axis.get_majorticklocs()),
                                (axis.get_minor_ticks(), axis.get_minorticklocs())):
                for tick, loc in zip(ticks, locs):
                    for label in (tick.label1, tick.label2):
                        every.add(id(label))
                        if (tick.get_visible() and label.get_visible() and label.get_text().strip()
                                and lo - eps <= loc <= hi + eps):
                            drawn.append(label)
    return every, drawn


def clipped_texts(fig: Figure) -> list[str]:
    """The texts of ``fig`` that reach beyond its canvas, each as ``'text' (side)``.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        On an Agg canvas (as :func:`doe.report._style.new_figure` makes them).
        The figure is laid out (constrained layout runs) but nothing is saved.

    Returns
    -------
    list of str
        Empty when every drawn text lies inside the canvas, within
        :data:`TOLERANCE_PX` pixels.
    """
    from doe.report._style import style

    with style():
        fig.draw_without_rendering()
        renderer = fig.canvas.get_renderer()
        canvas = fig.bbox
        ticks, drawn_ticks = _drawn_tick_labels(fig)
        texts = [t for t in fig.findobj(Text) if id(t) not in ticks] + drawn_ticks
        out = []
        for t in texts:
            if not t.get_visible() or not t.get_text().strip():
                continue
            box = t.get_window_extent(renderer)
            clip = t.get_clip_box() if t.get_clip_on() else None
            if clip is not None and not clip.overlaps(box):
                continue  # clipped to its axes and wholly outside them: not drawn
            if box.width == 0 and box.height == 0:
                continue
            sides = [name for name, over in (
                ("left", canvas.x0 - box.x0), ("right", box.x1 - canvas.x1),
                ("bottom", canvas.y0 - box.y0), ("top", box.y1 - canvas.y1)) if over > TOLERANCE_PX]
            if sides:
                out.append(f"{t.get_text()!r} ({', '.join(sides)})")
    return out
