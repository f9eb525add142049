"""A fit with one residual degree of freedom still gets a report: the plot that needs more says why it is missing.

Outside facts: statsmodels' own influence measures of the same least-squares fit
(an externally studentized residual leaves its run out, and with one residual
degree of freedom nothing is left to estimate the variance from).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import statsmodels.formula.api as smf
from statsmodels.stats.outliers_influence import OLSInfluence

from doe.pipeline import run_study

TWO_LEVEL = [('type = "ccd"\nface = "circumscribed"\nalpha = "rotatable"\ncenter = 1',
              'type = "full-factorial"\nlevels = 2'),
             ("fit = false", 'fit = true\nmodel = "interaction"\nsolve = "acceleration"')]


def test_one_residual_degree_of_freedom_reports_without_the_probability_plot(fake_model, write_study, tmp_path):
    out = tmp_path / "out"
    s = run_study(write_study(replace=TWO_LEVEL), out=out, workers=1)
    assert s.fit_error is None
    res = pd.read_csv(out / "results.csv")
    y = [c for c in res.columns if c.startswith("peak_force")][0]
    d = res.rename(columns={y: "y"})
    ols = smf.ols("y ~ (friction + mass + acceleration) ** 2", data=d).fit()
    assert ols.df_resid == 1
    assert np.isnan(OLSInfluence(ols).resid_studentized_external).all()
    page = (out / "report.html").read_text()
    assert "No normal probability plot: only 0 of the design runs have a studentized residual" in page
    assert not (out / "figures" / "normal_probability.png").exists()
    assert (out / "figures" / "pareto_effects.png").exists()  # one degree of freedom still gives t values

