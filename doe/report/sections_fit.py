"""How good the fit is: the headline's diagnostics, the paper's quadratic beside it, the refined limit's check.

The tables and figures of least squares (residuals, effects, coefficients, ANOVA,
canonical analysis) are drawn for a polynomial only.
"""

from __future__ import annotations

import functools

import numpy as np
import pandas as pd

from doe.report import conditions as cond
from doe.report import fig_diagnostics as fd
from doe.report import fig_surface as fs
from doe.report.answer import _adequacy_text, _relative, _warning_line, headline_surrogate, limit_accuracy
from doe.report.figure_keys import FIT_INPUTS, figure_key
from doe.report.html import Page, esc, fmt, p, table
from doe.report.inputs import StudyFolder
from doe.report.labels import display, warning_title
from doe.report.summary import _stat
from doe.report.words import _head, _pct, _u, _unit
from surrogate.quantiles import t_ppf


#: significance level of the Pareto chart's line and of the ANOVA reading
ALPHA = 0.05


def paper_section(page: Page, sf: StudyFolder, units: dict) -> None:
    """The paper's method: its quadratic (surrogate_quadratic.json), its Fig. 11 and its error against the simulator."""
    rs, target = sf.surrogate, sf.target
    r = fs.roles(rs.factors, sf.solve_for, sf.side, sf.tune)
    if not (r.solve and r.sweep and np.isfinite(target)):
        return
    sec = page.section("paper", "The paper's method: a quadratic on the design runs")
    acc = _relative(sf.limit_check) if sf.limit_check is not None and len(sf.limit_check) else None
    err = (f" Against the simulator's own first crossing at the {acc['n']} points of limit_check.csv its "
           f"limit is off by up to {_pct(acc['max'])} (median {_pct(acc['median'])})." if acc else "")
    sec.parts.append(p(
        f"The paper fits a quadratic response surface to the design runs and inverts it for the "
        f"{display(r.solve)} limit (surrogate_quadratic.json). It is kept here for comparison only: "
        f"the answer above comes from the refined surrogate.{err}"))
    warning = _warning_line(rs, "the paper's quadratic")

    def curves():
        fig = fs.limit_curves(rs, sf.design, r, target)
        if warning:
            warning_title(fig, warning)
        return fig

    page.figure(sec, "paper_limit_vs_" + r.sweep, curves,
                (f"{warning}. " if warning else "")
                + f"The paper's quadratic: {'largest' if r.side == 'upper' else 'smallest'} {display(r.solve)} "
                  f"keeping the predicted {display(rs.response)} at or below {fmt(target)}{_unit(units, rs.response)} "
                  f"against {display(r.sweep)} (paper Fig. 11).",
                key=figure_key(sf, "paper_limit_vs_" + r.sweep, FIT_INPUTS))
    if sf.limit_check is not None and len(sf.limit_check):
        lc = sf.limit_check.copy()
        lc = lc.rename(columns=_limit_headers(lc, rs.factors, r.solve, units))
        sec.parts.append(table(lc, table_id="paper-limit-check", scroll=True,
                               caption="limit_check.csv: the paper's quadratic's limit against the simulator's"))
    sec.parts.append("<h3>The quadratic's fit</h3>")
    sec.parts.append(cond.fit_stats_table(dict(rs.stats), rs.response_unit, table_id="paper-fit-stats"))
    if rs.validation:
        sec.parts.append(cond.validation_table(dict(rs.validation), rs.response_unit, table_id="paper-validation"))
    head = headline_surrogate(sf)
    if not head.supports["closed_form"]:  # else the diagnostics section shows a quadratic's already
        least_squares_diagnostics(page, sec, sf, rs, dict(rs.stats), units)


def refined_section(page: Page, sf: StudyFolder, units: dict) -> None:
    """The refined limit on its check grid: nominal and conservative, against the simulator."""
    from doe.report import fig_refine

    rs = sf.refined
    solve = sf.solve_for
    others = [f for f in rs.factors if f != solve]
    sec = page.section("refined", f"Refined {display(solve)} limit against the simulator")
    conf = (sf.study.get("refine") or {}).get("confidence")
    acc = limit_accuracy(sf)
    largest = (_pct(acc["max"]) if acc is not None and acc["file"] == "limits.csv"
               else "– (limits.csv holds no grid points)")
    sec.parts.append(p(
        f"The headline surrogate ({rs.kind}) was refined with simulations on its predicted "
        f"{sf.target:g}{_u(units, rs.response)} contour until its limit agreed with the simulator's "
        f"own first-crossing limit on a grid of {', '.join(display(o) for o in others)} it "
        f"never trained on (refine.csv; limits.csv). Largest error there: {largest}. The "
        "conservative limit keeps the one-sided prediction bound"
        + (f" at {100 * float(conf):g} %" if conf else "") + " under the target."))
    warning = _warning_line(rs, "the refined surrogate")
    if warning:
        sec.parts.append(f'<p class="warn limit-warning"><b>{esc(warning)}</b>.</p>')
    if others:
        page.figure(sec, "limit_nominal_conservative",
                    functools.partial(fig_refine.nominal_vs_conservative, sf.limits, others, solve, units,
                                      None if conf is None else float(conf), warning),
                    (f"{warning}. " if warning else "")
                    + f"Refined {solve} limit on its check grid: nominal (solid), conservative (dashed) "
                      "and the simulator's own limit (crosses), from limits.csv.",
                    key=figure_key(sf, "limit_nominal_conservative", FIT_INPUTS))
    sec.parts.append(_limits_table(
        sf.limits, rs, solve, units, "limits",
        caption="limits.csv (columns nominal_limit, conservative_limit, simulator_limit, rel_error, ...): the "
                "nominal and conservative limit, their statuses, the simulator's limit, the relative error and "
                "whether the simulator confirmed the limit within the tolerance"))
    _jumps_part(sec, sf, rs, solve, units)
    if sf.refine_rounds is not None:
        sec.parts.append(table(sf.refine_rounds, table_id="refine-rounds", scroll=True,
                               caption="refine.csv: one row per refinement round"))


def _jumps_part(sec, sf: StudyFolder, rs, solve: str, units: dict) -> None:
    """The check on both sides of the refined limit's jumps (verify_jumps.csv), in words and as a table."""
    record = (rs.verification or {}).get("jumps")
    if record is None:
        return
    sec.parts.append(p(f"Beside the limit's jumps (verify_jumps.csv): {record.get('claim', '')}. "
                       "These points were chosen by the surrogate, not at random: they do not count "
                       "towards the claim about the region."))
    if sf.jumps is not None and len(sf.jumps):
        sec.parts.append(_limits_table(
            sf.jumps, rs, solve, units, "limit-jumps",
            caption="verify_jumps.csv: one point on either side of each jump checked (side -1 below it, +1 "
                    "above), the nominal limit, the simulator's, the relative error and whether it is within "
                    "the tolerance"))


def _limits_table(df: pd.DataFrame, rs, solve: str, units: dict, table_id: str, caption: str) -> str:
    """limits.csv or verify_jumps.csv as a table: headers in words with units, the relative error in %."""
    shown = df.copy()
    shown["rel_error"] = [_pct(x) for x in shown["rel_error"]]
    shown = shown.rename(columns=_limit_headers(shown, rs.factors, solve, units))
    return table(shown, table_id=table_id, caption=caption)


def _limit_headers(df: pd.DataFrame, factors, solve: str, units: dict) -> dict:
    """limits.csv / limit_check.csv column -> header in words with its unit (the file's names go in the caption).

    Factor columns and ``*_limit`` / ``error`` (a difference of limits) carry
    their factor's unit; ``rel_error`` is a fraction, shown as a percentage.
    """
    out = {}
    for c in df.columns:
        if c in factors:
            out[c] = _head(c, units, c)
        elif c.endswith("_limit") or c == "error":
            out[c] = _head(c.replace("_", " "), units, solve)
        elif c == "rel_error":
            out[c] = "relative error"
        else:
            out[c] = c.replace("_", " ")
    return out


def diagnostics_section(page: Page, sf: StudyFolder, units: dict, rs=None) -> None:
    """The fit diagnostics of ``rs``, the headline surrogate (the paper's quadratic has its own section)."""
    rs = headline_surrogate(sf) if rs is None else rs
    sec = page.section("diagnostics", "Fit diagnostics" + (f" of the headline surrogate ({rs.kind})"
                                                           if sf.refined is not None else ""))
    st = dict(rs.stats)
    sec.parts.append(cond.fit_stats_table(st, rs.response_unit))
    adequacy = _adequacy_text(rs.adequacy)
    if adequacy:
        sec.parts.append(f"<p>{adequacy}</p>")
    page.figure(sec, "predicted_vs_simulated",
                functools.partial(fd.predicted_vs_simulated, rs, sf.results, sf.validation, sf.target),
                "Surrogate prediction against the simulator for the design runs and the held-out validation runs.",
                key=figure_key(sf, "predicted_vs_simulated", FIT_INPUTS))
    page.figure(sec, "residuals_vs_fitted", functools.partial(fd.residuals_vs_fitted, rs, sf.results),
                "Residuals of the design runs against the fitted values.",
                key=figure_key(sf, "residuals_vs_fitted", FIT_INPUTS))
    if rs.supports["closed_form"]:  # a polynomial: its coefficients, ANOVA and residual plots
        least_squares_diagnostics(page, sec, sf, rs, st, units)
    else:
        sec.parts.append(p(f"The {rs.kind} surrogate has no coefficients: the least-squares "
                           "diagnostics (studentized residuals, Pareto chart, coefficient, ANOVA and canonical "
                           "tables) do not apply to it; the validation and the limit check below do."))
    if rs.validation:
        sec.parts.append("<h3>Validation on held-out runs</h3>")
        sec.parts.append(cond.validation_table(dict(rs.validation), rs.response_unit))
    if sf.limit_check is not None and sf.refined is None:  # a refined folder's checks the paper's quadratic
        sec.parts.append("<h3>Surrogate limit against the simulator</h3>")
        chk = sf.limit_check.rename(columns=_limit_headers(sf.limit_check, rs.factors, sf.solve_for, units))
        sec.parts.append(table(chk, table_id="limit-check",
                               caption=f"{sf.solve_for} limit found by root-finding on the simulator against the "
                                       "surrogate's (limit_check.csv, columns true_limit, surrogate_limit, error, "
                                       "...; error = surrogate − true)"))


def least_squares_diagnostics(page: Page, sec, sf: StudyFolder, rs, st: dict, units: dict) -> None:
    """The diagnostics of a fitted polynomial (the quadratic kind): residual plots, effects and its tables."""
    try:
        finite = int(np.isfinite(fd.studentized_residuals(rs)).sum())
    except KeyError:
        finite = None
    if finite is not None and finite >= 3:
        page.figure(sec, "normal_probability", functools.partial(fd.normal_probability, rs),
                    "Normal probability plot of the studentized residuals.",
                    key=figure_key(sf, "normal_probability", FIT_INPUTS))
    elif finite is not None:
        # with one residual degree of freedom or none, a run left out leaves no variance to scale by
        sec.parts.append(p(f"No normal probability plot: only {finite} of the design runs have a "
                           "studentized residual (the fit leaves too few residual degrees of freedom)."))
    coefs = rs.coefficients
    tcol = fd.column(coefs, "t", "t value", "t_value", "tvalue", "t_stat")
    eff = pd.DataFrame({"term": [str(i) for i in coefs.index], "t": coefs[tcol].to_numpy(float)})
    eff = eff[eff["term"].str.lower() != "intercept"]
    df_resid = _stat(st, "df_resid", "df_residual", "dof_resid", default=None)
    if df_resid is None:
        df_resid = len(sf.done) - len(coefs)
    if df_resid < 1:
        sec.parts.append(p("No Pareto chart of effects: the fit has no residual degrees of freedom, so "
                           "no effect has a standard error (the surface passes through every run)."))
    else:
        _pareto(page, sec, sf, eff, float(t_ppf(1 - ALPHA / 2, df_resid)), df_resid)
    _coefficient_tables(page, sec, sf, rs, st, units)


def _pareto(page: Page, sec, sf: StudyFolder, eff, t_crit: float, df_resid) -> None:
    page.figure(sec, "pareto_effects", functools.partial(fd.pareto, eff, t_crit, ALPHA),
                f"Pareto chart of standardised effects; terms beyond the line are significant at α = {ALPHA:g} "
                f"({int(df_resid)} residual degrees of freedom).",
                key=figure_key(sf, "pareto_effects", FIT_INPUTS))


def _coefficient_tables(page: Page, sec, sf: StudyFolder, rs, st: dict, units: dict) -> None:
    """The polynomial's coefficient (coded and natural), ANOVA, canonical and rsm tables."""
    coefs = rs.coefficients
    sec.parts.append("<h3>Coefficients in coded units</h3>")
    ru = _unit(units, rs.response).strip()
    in_unit = (f"; coef, std_err, ci_low and ci_high in {ru}" if ru and not rs.transform
               else "")
    sec.parts.append(table(cond.denoise_frame(coefs), table_id="coefficients", index=True,
                           caption=f"Coefficients of the quadratic in coded units (-1 = low, +1 = high){in_unit}"))
    nat = rs.natural_coefficients
    if nat is not None:
        nat = cond.denoise_frame(nat)
        tu = cond.term_units(rs)
        if len(tu) == len(nat) and list(nat.index) == list(rs.terms):
            nat = nat.assign(unit=tu)
        sec.parts.append("<h3>Coefficients in natural units</h3>")
        sec.parts.append(table(nat, table_id="natural-coefficients", index=True,
                               caption="Coefficients of the quadratic in natural units"
                                       + ("; unit: of coef, std_err, ci_low and ci_high" if "unit" in nat else "")))
    sec.parts.append("<h3>Analysis of variance</h3>")
    sec.parts.append(table(cond.denoise_frame(rs.anova), table_id="anova", index=True, caption="ANOVA of the fitted quadratic"))
    note = _stat(st, "lack_of_fit_note", default="")
    if note:
        sec.parts.append(p(str(note)))
    sec.parts.append("<h3>Canonical analysis</h3>")
    sec.parts.append(cond.canonical_html(rs.canonical, rs.factors, units))
    from doe.report.sections_rsm import rsm_tables

    rsm_tables(sec, rs, units)  # sequential ANOVA; steepest paths when the optimum is on the edge
