"""The refined limit on its check grid: nominal, conservative and the simulator's (limits.csv)."""

from __future__ import annotations

import matplotlib
import pandas as pd
from matplotlib.figure import Figure

from doe.report._style import new_figure, quantity, style, unit_label
from doe.report.labels import warning_title


def nominal_vs_conservative(limits: pd.DataFrame, others: list[str], solve: str, units: dict,
                            confidence: float | None, warning: str = "") -> Figure:
    """The refined limit against the first other factor, one colour per level of the second.

    Solid: the nominal limit; dashed: the conservative one (``confidence``);
    dots: the simulator's own first-crossing limit at the same point.
    """
    x = others[0]
    by = others[1] if len(others) > 1 else None
    with style():
        fig = new_figure(height=4.4)
        ax = fig.subplots()
        cmap = matplotlib.colormaps["plasma"]
        groups = list(limits.groupby(by, sort=True)) if by else [(None, limits)]
        for i, (lev, g) in enumerate(groups):
            g = g.sort_values(x)
            color = cmap(0.85 * i / max(len(groups) - 1, 1))
            label = quantity(by, lev, units.get(by)) if by else "nominal"
            ax.plot(g[x], g["nominal_limit"], color=color, marker="o", ms=3, label=label)
            ax.plot(g[x], g["conservative_limit"], color=color, ls="--", lw=1.0)
            ax.plot(g[x], g["simulator_limit"], ls="none", marker="x", color=color, ms=6)
        ax.plot([], [], color="k", ls="--", lw=1.0,
                label="conservative" + (f" ({100 * confidence:g} %)" if confidence else ""))
        ax.plot([], [], color="k", ls="none", marker="x", label="simulator's own limit")
        ax.set_xlabel(unit_label(x, units.get(x)))
        ax.set_ylabel(unit_label(f"{solve} limit", units.get(solve)))
        ax.set_title(f"Refined {solve.replace('_', ' ')} limit: nominal, conservative and the simulator's")
        if warning:
            warning_title(fig, warning)
        # below the axes: at the right it sat under the (wrapped) warning and the title
        fig.legend(loc="outside lower center", ncols=4, frameon=False)
    return fig


__all__ = ["nominal_vs_conservative"]
