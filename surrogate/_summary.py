"""Plain-text summary of a response surface, laid out like Design-Expert and R rsm."""

from __future__ import annotations

import math

import numpy as np

from surrogate._polynomial import INTERCEPT
from surrogate.units import display_unit


def _g(v, digits: int = 4) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return f"{v:.{digits}g}"


def _p(v) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return "< 0.0001" if v < 1e-4 else f"{v:.4f}"


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    widths = [max(len(r[i]) for r in [header] + rows) for i in range(len(header))]
    fmt = lambda r: "  ".join(  # noqa: E731
        c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(r, widths))
    )
    return [fmt(header), "-" * len(fmt(header))] + [fmt(r) for r in rows]


def _unit(u: str) -> str:
    return f" [{display_unit(u)}]" if u else ""


def summary_text(rs) -> str:
    """The summary printed by ``doe fit`` and returned by ``ResponseSurface.summary``."""
    out = _header(rs)
    for part in (_coefficients, _equation, _anova, _fit_statistics, _stationary_point, _diagnostics, _checks):
        out += part(rs)
    return "\n".join(out) + "\n"


def _header(rs) -> list[str]:
    """The model, its runs, coding, transform and reduction."""
    s = rs.stats
    out: list[str] = []
    ru = _unit(rs.response_unit)
    order = {"quadratic": "second-order", "first-order": "first-order",
             "interaction": "first-order + two-factor interaction"}[getattr(rs, "model_order", "quadratic")]
    out.append(f"Response surface for {rs.response}{ru}: {order} model in "
               f"{', '.join(rs.factors)} (coded units)")
    blocks = getattr(rs, "blocks", None)
    if blocks:
        at = ("averaged over the blocks (equal weights)" if blocks.get("at") is None
              else f"at block {blocks['at']}")
        out.append(f"Blocks: {blocks['column']} = {', '.join(blocks['levels'])} as a fixed effect "
                   f"(reference {blocks['reference']}; no squares or interactions); predictions {at}")
    dropped = s.get("n_dropped", 0)
    out.append(f"Runs used: {s['n']}" + (f" ({dropped} dropped: factor or response missing, e.g. failed runs)"
                                          if dropped else ""))
    col = s.get("collapsed_replicates")
    if col:
        pairs = ", ".join(f"{a} = {b}" for a, b in list(col["dropped"].items())[:6])
        out.append(f"  {len(col['dropped'])} identical runs counted once ({col['rule']}; run {pairs})")
    if s.get("residual_variance_is"):
        out.append(f"  Residual variance s² is {s['residual_variance_is']}.")
    if rs.study_hash:
        out.append(f"Study hash: {rs.study_hash}")
    src = ("the study's factor ranges / given coding" if rs.coding_source == "given"
           else "the data's min and max (no coding given)")
    out.append(f"Coding from {src}: coded = (natural - centre) / half-range")
    for f in rs.factors:
        lo, hi = rs.coding[f]
        out.append(f"  {f}{_unit(rs.units[f])}: {lo:g} .. {hi:g}  ->  -1 .. +1")
    if rs.transform == "log":
        out.append("Transform: natural log of the response; statistics below are on the log scale, "
                   "predictions and intervals are back-transformed.")
    elif rs.transform == "boxcox":
        out.append(f"Transform: Box-Cox, lambda = {rs.boxcox_lambda:.4f} (maximum of the profile "
                   "likelihood, scipy); statistics below are on the transformed scale, predictions "
                   "and intervals are back-transformed.")
    if rs.reduction is not None:
        removed = rs.reduction.get("removed") or []
        what = ", ".join(f"{r['term']} (p = {r['p_value']:.3g})" for r in removed) or "nothing"
        out.append(f"Reduction: hierarchical backward elimination at alpha = {rs.reduction['alpha']:g}; "
                   f"removed {what}.")
    return out


def _coefficients(rs) -> list[str]:
    """The coefficient table in coded units, with their t tests and intervals."""
    s = rs.stats
    out = [""]
    out.append("Coefficients (coded units)")
    c = rs.coefficients
    level = 100 * (1 - s.get("alpha", 0.05))
    rows = [[t, _g(r.coef, 6), _g(r.std_err), _g(r.t), _p(r.p_value), _g(r.ci_low, 5), _g(r.ci_high, 5)]
            for t, r in c.iterrows()]
    out += _table(["Term", "Estimate", "Std. Error", "t value", "Pr(>|t|)",
                   f"{level:g}% CI low", "high"], rows)
    return out


def _equation(rs) -> list[str]:
    """The fitted equation in natural units (on the transformed scale, if any)."""
    out = [""]
    out.append("Final equation in natural units")
    parts = []
    for t, r in rs.natural_coefficients.iterrows():
        coef = r.coef
        if t == INTERCEPT:
            parts.append(f"{coef:.6g}")
        else:
            parts.append(f"{'-' if coef < 0 else '+'} {abs(coef):.6g} * {t}")
    lhs = {"log": f"ln({rs.response})", "boxcox": f"BoxCox({rs.response})"}.get(rs.transform, rs.response)
    out.append(f"  {lhs} = " + " ".join(parts))
    return out


def _anova(rs) -> list[str]:
    """The ANOVA tables: partial (Type III) and, where stored, sequential (rsm's)."""
    out = [""]
    out.append("Analysis of variance (partial sums of squares, Type III)")
    rows = [[src, _g(r.sum_sq, 6), f"{r.df:g}", _g(r.mean_sq, 6), _g(r.F), _p(r.p_value)]
            for src, r in rs.anova.iterrows()]
    out += _table(["Source", "Sum of Squares", "df", "Mean Square", "F value", "p-value"], rows)
    seq = getattr(rs, "sequential_anova", None)
    if seq is not None and rs._stores_sequential():
        out.append("")
        out.append("Analysis of variance (sequential sums of squares, rsm's FO / TWI / PQ table)")
        rows = [[src, _g(r.sum_sq, 6), f"{r.df:g}", _g(r.mean_sq, 6), _g(r.F), _p(r.p_value)]
                for src, r in seq.iterrows()]
        out += _table(["Source", "Sum of Squares", "df", "Mean Square", "F value", "p-value"], rows)
    return out


def _fit_statistics(rs) -> list[str]:
    """Design-Expert's fit statistics block and the lack-of-fit test."""
    s = rs.stats
    out = [""]
    left = [("Std. Dev.", _g(s["rmse"])), ("Mean", _g(s["mean"], 6)),
            ("C.V. %", _g(s["cv_percent"], 3)), ("PRESS", _g(s["press"]))]
    right = [("R-Squared", _g(s["r2"])), ("Adj R-Squared", _g(s["adj_r2"])),
             ("Pred R-Squared", _g(s["pred_r2"])), ("Residual df", str(s["df_resid"]))]
    for (a, av), (b, bv) in zip(left, right):
        out.append(f"  {a:<10}{av:>12}    {b:<15}{bv:>10}")
    out.append("")
    out.append("Lack of fit: " + s["lack_of_fit_note"])
    return out


def _stationary_point(rs) -> list[str]:
    """The canonical analysis: the stationary point, its kind, the eigen-system."""
    ru = _unit(rs.response_unit)
    out = [""]
    can = rs.canonical
    out.append("Stationary point (canonical analysis)")
    if can["kind"] == "ridge":
        out.append("  " + can["note"])
    else:
        rows = [[f, f"{can['stationary_coded'][f]:.4g}",
                 f"{can['stationary_natural'][f]:.6g}", display_unit(rs.units[f])] for f in rs.factors]
        out += ["  " + line for line in _table(["Factor", "coded", "natural", "unit"], rows)]
        where = "inside" if can["inside"] else "OUTSIDE"
        out.append(f"  Predicted {rs.response} there: {_g(can['predicted'], 6)}{ru}; "
                   f"a {can['kind']}, {where} the coded region [-1, 1]^{len(rs.factors)}")
    out.append("  Eigenvalues: " + ", ".join(f"{v:.4g}" for v in can["eigenvalues"]))
    vec = np.asarray(can["eigenvectors"])
    for i, f in enumerate(rs.factors):
        out.append(f"  {f:>12}: " + "  ".join(f"{v:8.4f}" for v in vec[i]))
    return out


def _diagnostics(rs) -> list[str]:
    """The largest leverage, Cook's distance and studentized residual, with their runs."""
    s = rs.stats
    out: list[str] = []
    infl = rs.influence
    if len(infl):
        out.append("")
        out.append("Diagnostics")
        h_run = infl["leverage"].idxmax()
        cd = infl["cooks_d"].abs()
        st = infl["studentized_external"].abs()
        out.append(f"  largest leverage {infl['leverage'].max():.3f} (run {h_run}); "
                   f"average p/n = {s['p'] / s['n']:.3f}")
        if cd.notna().any():
            out.append(f"  largest Cook's distance {cd.max():.3g} (run {cd.idxmax()})")
        if st.notna().any():
            out.append(f"  largest |externally studentized residual| {st.max():.3g} (run {st.idxmax()})")
    return out


def _checks(rs) -> list[str]:
    """The validation on held-out runs, the limit check against the simulator and the verdicts."""
    ru = _unit(rs.response_unit)
    out = [""]
    v = rs.validation
    if v:
        out.append(f"Validation on held-out runs (n = {v['n']}"
                   + (f", {v['n_dropped']} failed dropped" if v.get("n_dropped") else "") + ")")
        out.append(f"  RMSE {_g(v['rmse'])}{ru} ({_g(v['rmse_pct_of_range'], 3)}% of the response range), "
                   f"max |error| {_g(v['max_abs_error'])}{ru} ({_g(v['max_abs_error_pct_of_range'], 3)}%), "
                   f"mean |error| {_g(v['mean_abs_error'])}{ru}, out-of-sample R² {_g(v['r2'])}")
    else:
        out.append("Validation on held-out runs: none yet (rs.validate(data) or the study's validation set).")
    if rs.limit_check:
        out.append("Limit check against the simulator:")
        for row in rs.limit_check:
            if isinstance(row, dict):
                out.append("  " + ", ".join(f"{k} = {_g(val) if isinstance(val, float) else val}"
                                            for k, val in row.items()))
            else:
                out.append(f"  {row}")
    out.append("")
    out.append(f"Adequacy: {rs.adequacy}")
    if rs.adequacy != rs.fit_adequacy:
        out.append(f"Fit diagnostics: {rs.fit_adequacy}")
    return out
