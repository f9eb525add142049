"""Figures and tables of the coupled LWR + rigid HOBM study (paper Fig. 9).

Pure functions over ``torques.csv``'s table (columns ``t`` [s], ``tau1``..``tau6``
without the HOBM, ``tau1_hobm``..``tau6_hobm`` with it [N*m]).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from doe.report._style import new_figure, style, unit_label

JOINTS = tuple(range(1, 7))


def _check(torques: pd.DataFrame) -> None:
    need = ["t"] + [f"tau{i}" for i in JOINTS] + [f"tau{i}_hobm" for i in JOINTS]
    missing = [c for c in need if c not in torques.columns]
    if missing:
        raise ValueError(f"torques table lacks columns {', '.join(missing)}")


def fig9(torques: pd.DataFrame) -> Figure:
    """The LWR's input torques (a) without and (b) with the HOBM, six joints vs time.

    Both panels share the torque axis, so the HOBM's effect reads off directly.
    """
    _check(torques)
    t = torques["t"].to_numpy(float)
    with style():
        fig = new_figure(height=5.4)
        axes = fig.subplots(2, 1, sharex=True, sharey=True)
        for ax, suffix, title in zip(axes, ("", "_hobm"), ("(a) without HOBM", "(b) with the HOBM")):
            for i in JOINTS:
                ax.plot(t, torques[f"tau{i}{suffix}"].to_numpy(float), label=f"τ{i}")
            ax.set_ylabel(unit_label("joint torque", "N*m"))
            ax.set_title(f"{title}: input torques of the LWR", loc="left")
        axes[-1].set_xlabel(unit_label("time t", "s"))
        axes[0].legend(loc="upper right", frameon=False, ncol=6)
    return fig


#: a ratio against a joint whose peak without the HOBM is below this share of the largest is omitted
RATIO_BASELINE = 0.01


def peak_table(torques: pd.DataFrame) -> pd.DataFrame:
    """Each joint's peak |torque| without and with the HOBM, and their ratio.

    Peaks below 1e-9 of the largest are round-off and given as 0; the ratio is
    omitted (NaN) where the joint carries less than :data:`RATIO_BASELINE` of the
    largest peak without the HOBM (a ratio against a near-zero torque says nothing).

    Returns
    -------
    DataFrame
        Index ``joint`` (1..6); columns ``peak_without [N*m]``, ``peak_with [N*m]``
        and ``ratio [-]`` (with / without).
    """
    _check(torques)
    without = np.array([np.abs(torques[f"tau{i}"].to_numpy(float)).max() for i in JOINTS])
    with_h = np.array([np.abs(torques[f"tau{i}_hobm"].to_numpy(float)).max() for i in JOINTS])
    scale = max(float(without.max()), float(with_h.max()), 1e-300)
    without = np.where(without < 1e-9 * scale, 0.0, without)
    with_h = np.where(with_h < 1e-9 * scale, 0.0, with_h)
    base = max(float(without.max()), 1e-300)
    ok = without >= RATIO_BASELINE * base
    ratio = np.where(ok, with_h / np.where(ok, without, 1.0), np.nan)
    return pd.DataFrame(
        {"peak_without [N*m]": without, "peak_with [N*m]": with_h, "ratio [-]": ratio},
        index=pd.Index(list(JOINTS), name="joint"),
    )
