"""Equal replicates on a plain table are all counted, as R rsm counts them.

Lab data whose centre replicates were rounded to whole units hold equal
responses at one setting. They are real replicates: R's ``rsm`` (and every
textbook lack-of-fit test) takes the pure error from all of them. Counting them
once (``collapse_replicates=True``, meant for a deterministic simulation) removes
pure-error degrees of freedom and can change the test's conclusion. The outside
truths: rsm 2.10.6's printed lack of fit for ChemReact without blocks (README of
/work/shared/data/rsm_reference: F 2.3170, p 0.1928, copied here as literals) and,
for the rounded data, the same test from its definition, computed by statsmodels'
``anova_lm`` of the quadratic against the cell-means model.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import statsmodels.formula.api as smf
from statsmodels.stats.anova import anova_lm

import surrogate

CODING = {"Time": (80, 90), "Temp": (170, 180)}
CHEMREACT = pd.DataFrame(
    [(80, 170, 80.5), (80, 180, 81.5), (90, 170, 82.0), (90, 180, 83.5), (85, 175, 83.9), (85, 175, 84.3),
     (85, 175, 84.0), (85, 175, 79.7), (85, 175, 79.8), (85, 175, 79.5), (92.07, 175, 78.4),
     (77.93, 175, 75.6), (85, 182.07, 78.5), (85, 167.93, 77.0)],
    columns=["Time", "Temp", "Yield"])


def _lack_of_fit_by_definition(d: pd.DataFrame):
    """rsm's lack-of-fit F test: the second-order model against one mean per distinct setting."""
    c = d.assign(x1=(d.Time - 85) / 5, x2=(d.Temp - 175) / 5,
                 cell=[f"{a}/{b}" for a, b in zip(d.Time, d.Temp)])
    so = smf.ols("Yield ~ x1 + x2 + I(x1 * x2) + I(x1 ** 2) + I(x2 ** 2)", data=c).fit()
    cells = smf.ols("Yield ~ C(cell)", data=c).fit()
    row = anova_lm(so, cells).iloc[1]
    return float(row["F"]), float(row["Pr(>F)"]), int(cells.df_resid)


def test_plain_table_keeps_every_run_and_matches_rsm():
    rs = surrogate.fit(CHEMREACT, ["Time", "Temp"], "Yield", coding=CODING)
    lof = rs.stats["lack_of_fit"]
    assert rs.stats["n"] == 14 and "collapsed_replicates" not in rs.stats
    # summary(rsm(Yield ~ SO(x1, x2), data = ChemReact)): Lack of fit 3 df, F 2.3170, p 0.1928; pure error 5 df
    assert lof["df_lack_of_fit"] == 3 and lof["df_pure_error"] == 5
    assert lof["F"] == pytest.approx(2.3170, abs=5e-5) and lof["p_value"] == pytest.approx(0.1928, abs=5e-5)


def test_rounded_centre_replicates_are_real_replicates():
    rounded = CHEMREACT.assign(Yield=CHEMREACT.Yield.round())  # centre runs 84, 84, 84, 80, 80, 80
    F, p, df_pe = _lack_of_fit_by_definition(rounded)
    rs = surrogate.fit(rounded, ["Time", "Temp"], "Yield", coding=CODING)
    lof = rs.stats["lack_of_fit"]
    assert rs.stats["n"] == 14 and lof["df_pure_error"] == df_pe == 5
    assert lof["F"] == pytest.approx(F, rel=1e-10) and lof["p_value"] == pytest.approx(p, rel=1e-10)
    # asked to, the fit counts the equal runs once: 4 runs and 4 pure-error df fewer, another test
    collapsed = surrogate.fit(rounded, ["Time", "Temp"], "Yield", coding=CODING, collapse_replicates=True)
    kept = rounded.drop(index=[5, 6, 8, 9])  # the first of each equal pair is kept
    assert sorted(collapsed.stats["collapsed_replicates"]["dropped"]) == [5, 6, 8, 9]
    Fc, pc, df_pec = _lack_of_fit_by_definition(kept)
    lofc = collapsed.stats["lack_of_fit"]
    assert lofc["df_pure_error"] == df_pec == 1
    assert lofc["p_value"] == pytest.approx(pc, rel=1e-10) and abs(lofc["p_value"] - p) > 0.3
    np.testing.assert_allclose(collapsed.predict(rounded), smf.ols(
        "Yield ~ x1 + x2 + I(x1 * x2) + I(x1 ** 2) + I(x2 ** 2)",
        data=kept.assign(x1=(kept.Time - 85) / 5, x2=(kept.Temp - 175) / 5)).fit().predict(
        rounded.assign(x1=(rounded.Time - 85) / 5, x2=(rounded.Temp - 175) / 5)), rtol=1e-10)
