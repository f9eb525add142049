"""Fit diagnostics of a response surface, from the surrogate and the simulated runs."""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from scipy import stats

from doe.report._style import TARGET_COLOR, new_figure, pretty_unit, style, unit_label
from doe.report.labels import display


def column(df: pd.DataFrame, *candidates: str) -> str:
    """The first of ``candidates`` that is a column of ``df`` (case-insensitive)."""
    lower = {str(c).lower(): c for c in df.columns}
    for c in candidates:
        if c.lower() in lower:
            return lower[c.lower()]
    raise KeyError(f"none of {candidates} in columns {list(df.columns)}")


def predicted(rs, df: pd.DataFrame) -> np.ndarray:
    """Surrogate prediction at each row's factor values."""
    return np.asarray(rs.predict(**{f: df[f].to_numpy(float) for f in rs.factors}), dtype=float)


def _done(df: pd.DataFrame | None, response: str) -> pd.DataFrame:
    if df is None or response not in df.columns:
        return pd.DataFrame()
    ok = df["status"] == "done" if "status" in df.columns else np.ones(len(df), bool)
    out = df[ok & np.isfinite(df[response].to_numpy(float))]
    return out


def predicted_vs_simulated(rs, results: pd.DataFrame, validation: pd.DataFrame | None,
                           target: float) -> Figure:
    """Surrogate prediction against the simulator for design and validation runs."""
    y = rs.response
    unit = rs.units.get(y, "")
    with style():
        fig = new_figure(width=4.6, height=4.2)
        ax = fig.subplots()
        allv = []
        for df, label, marker, color in ((_done(results, y), "design runs", "o", "#1f77b4"),
                                         (_done(validation, y), "validation runs (held out)", "s", "#ff7f0e")):
            if df.empty:
                continue
            sim, pred = df[y].to_numpy(float), predicted(rs, df)
            allv += [sim, pred]
            ax.scatter(sim, pred, s=22, marker=marker, facecolor="none", edgecolor=color,
                       label=f"{label} (n = {len(df)})")
        v = np.concatenate(allv)
        lo, hi = float(v.min()), float(v.max())
        pad = 0.05 * (hi - lo or 1.0)
        ax.plot([lo - pad, hi + pad], [lo - pad, hi + pad], color="k", lw=0.8, label="prediction = simulation")
        if lo <= target <= hi:
            ax.axhline(target, color=TARGET_COLOR, lw=0.8, ls="--")
            ax.axvline(target, color=TARGET_COLOR, lw=0.8, ls="--", label=f"target {target:g} {pretty_unit(unit)}".strip())
        ax.set_xlim(lo - pad, hi + pad)
        ax.set_ylim(lo - pad, hi + pad)
        ax.set_aspect("equal")
        ax.set_xlabel(unit_label("simulated " + display(y), unit))
        ax.set_ylabel(unit_label("predicted " + display(y), unit))
        ax.legend(loc="upper left", frameon=False)
    return fig


def residuals_vs_fitted(rs, results: pd.DataFrame) -> Figure:
    """Raw residuals (simulated - predicted) of the design runs against the fitted values."""
    y = rs.response
    unit = rs.units.get(y, "")
    df = _done(results, y)
    fitted = predicted(rs, df)
    resid = df[y].to_numpy(float) - fitted
    with style():
        fig = new_figure(width=4.6, height=3.4)
        ax = fig.subplots()
        ax.scatter(fitted, resid, s=22, facecolor="none", edgecolor="#1f77b4", label="design runs")
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_xlabel(unit_label("fitted " + display(y), unit))
        ax.set_ylabel(unit_label("residual (simulated - fitted)", unit))
        ax.legend(loc="best", frameon=False)
    return fig


def studentized_residuals(rs) -> np.ndarray:
    """Externally (or internally) studentized residuals from ``rs.influence``."""
    inf = rs.influence
    col = column(inf, "studentized_external", "externally_studentized", "student_resid", "studentized",
                 "studentized_residual", "internally_studentized", "studentized_residuals")
    return inf[col].to_numpy(float)


def normal_probability(rs) -> Figure:
    """Normal probability plot of the studentized residuals (Design-Expert's first check)."""
    r = studentized_residuals(rs)
    r = r[np.isfinite(r)]
    (osm, osr), (slope, intercept, _) = stats.probplot(r, dist="norm")
    with style():
        fig = new_figure(width=4.6, height=3.4)
        ax = fig.subplots()
        ax.scatter(osr, osm, s=22, facecolor="none", edgecolor="#1f77b4", label="design runs")
        x = np.array([osr.min(), osr.max()])
        ax.plot(x, (x - intercept) / slope, color="k", lw=0.8, label="normal line")
        ax.set_xlabel("studentized residual [-]")
        ax.set_ylabel("normal quantile [-]")
        ax.legend(loc="upper left", frameon=False)
    return fig


def pareto(effects: pd.DataFrame, t_crit: float, alpha: float) -> Figure:
    """Pareto chart of standardised effects |t| with the two-sided significance line.

    Parameters
    ----------
    effects : DataFrame with columns ``term`` and ``t``
        One row per model term (intercept excluded).
    t_crit : float
        Critical |t| at significance level ``alpha`` with the residual degrees of freedom.
    """
    e = effects.assign(abs_t=effects["t"].abs()).sort_values("abs_t")
    with style():
        fig = new_figure(width=5.2, height=0.28 * len(e) + 1.2)
        ax = fig.subplots()
        colors = ["#1f77b4" if v >= t_crit else "0.65" for v in e["abs_t"]]
        ax.barh(e["term"], e["abs_t"], color=colors)
        ax.axvline(t_crit, color=TARGET_COLOR, lw=1.2, ls="--",
                   label=f"|t| = {t_crit:.3g} (two-sided, α = {alpha:g})")
        ax.set_xlabel("standardised effect |t| = |coefficient| / standard error [-]")
        ax.grid(axis="y", visible=False)
        ax.legend(loc="lower right", frameon=False)
    return fig
