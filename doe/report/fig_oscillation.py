"""The links' oscillation after the robot stops (paper Fig. 10) and peak effort vs friction."""

from __future__ import annotations

import matplotlib
import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from doe.report._style import TARGET_COLOR, new_figure, pretty_unit, quantity, style, unit_label
from doe.report.labels import display, wrap

#: trace columns of the HOBM's link angles, panel (a) and (b) of Fig. 10
ANGLES = (("phi1", "link 1"), ("phi2", "link 2"))


def _label(row: pd.Series, factors: list[str], units: dict[str, str]) -> str:
    return ", ".join(quantity(f, row[f], units.get(f)) for f in factors)


def fig10(runs: list[tuple[pd.Series, pd.DataFrame, float]], factors: list[str],
          units: dict[str, str]) -> Figure:
    """Link-1 and link-2 angles after the stop, one curve per run.

    Parameters
    ----------
    runs : list of (results row, trace, stop time [s])
        Sorted in the order the legend should list them (by friction).
    factors : list of str
        Factors that vary between the runs (named in the legend).
    """
    cmap = matplotlib.colormaps["viridis"]
    with style():
        fig = new_figure(height=5.2)
        axes = fig.subplots(2, 1, sharex=True)
        for i, (row, trace, t_stop) in enumerate(runs):
            after = trace["t"].to_numpy(float) >= t_stop
            tt = trace["t"].to_numpy(float)[after] - t_stop
            color = cmap(0.9 * i / max(len(runs) - 1, 1))
            for ax, (col, _) in zip(axes, ANGLES):
                if col in trace.columns:
                    ax.plot(tt, trace[col].to_numpy(float)[after], color=color, lw=1.1,
                            label=_label(row, factors, units))
        for ax, (col, name), tag in zip(axes, ANGLES, "ab"):
            ax.set_ylabel(unit_label(f"{name} angle {col}", "rad"))
            ax.set_title(f"({tag}) oscillation of {name} of the HOBM after the robot stops", loc="left")
        axes[-1].set_xlabel(unit_label("time after the stop", "s"))
        fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", frameon=False,
                   ncol=min(len(runs), 4))
    return fig


def effort_vs_factor(results: pd.DataFrame, factor: str, responses: list[str],
                     units: dict[str, str], target: float | None) -> Figure:
    """Peak efforts of the done runs against one factor (the friction).

    A response whose values equal an earlier one's at every run (the peak over
    the cycle is reached during the motion, say) is not drawn as a second curve
    hidden under the first: the first curve's label names both, "(identical)".
    """
    df = results[results["status"] == "done"].sort_values(factor)
    groups: list[list[str]] = []
    for r in responses:
        y = df[r].to_numpy(float)
        same = next((g for g in groups if np.allclose(df[g[0]].to_numpy(float), y, rtol=1e-9, atol=0.0,
                                                      equal_nan=True)), None)
        if same is None:
            groups.append([r])
        else:
            same.append(r)
    with style():
        fig = new_figure(width=5.5, height=4.0)
        ax = fig.subplots()
        markers = "osD^v<>"
        for g, m in zip(groups, markers):
            label = " = ".join(display(r) for r in g) + (" (identical)" if len(g) > 1 else "")
            ax.plot(df[factor], df[g[0]], marker=m, ms=4, label=wrap(label, 2.4, 8))
        unit = next((units[r] for r in responses if units.get(r)), "")
        if target is not None:
            ax.axhline(target, color=TARGET_COLOR, ls="--", lw=1.2, label=f"target {target:g} {pretty_unit(unit)}".strip())
        ax.set_xlabel(unit_label(factor, units.get(factor)))
        ax.set_ylabel(unit_label("peak robot effort", unit))
        # below the axes: inside, the target line ran through the legend's text
        fig.legend(loc="outside lower center", frameon=False, ncols=2)
    return fig
