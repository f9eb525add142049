"""The coefficient tables' p-values and confidence intervals against R's rsm and statsmodels.

Outside truths: R 4.2.2 / rsm 2.10.6 ``summary()`` and ``confint()`` of ChemReact without
its block term and of codata (rsm_reference/r_values_chem_codata.csv, copied here as
literals so that no test needs R or that folder), and statsmodels' own OLS ``pvalues`` and
``conf_int(alpha)`` on the same design matrix, in coded and in natural units, at the
default 95 % and at another level. A two-sided interval at level 1 - alpha uses
t(1 - alpha/2, df); a p-value is the two-sided tail 2 P(T > |t|).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from statsmodels.regression.linear_model import OLS

import surrogate

CHEM_CODING = {"Time": (80, 90), "Temp": (170, 180)}
CHEM = [(80, 170, 80.5), (80, 180, 81.5), (90, 170, 82.0), (90, 180, 83.5),
        (85, 175, 83.9), (85, 175, 84.3), (85, 175, 84.0),
        (85, 175, 79.7), (85, 175, 79.8), (85, 175, 79.5), (92.07, 175, 78.4),
        (77.93, 175, 75.6), (85, 182.07, 78.5), (85, 167.93, 77.0)]
CODATA_CODING = {"Ethanol": (0.1, 0.3), "AF": (14, 16)}
ETHANOL = [0.1, 0.1, 0.2, 0.2, 0.3, 0.3] * 3
AF = [14] * 6 + [15] * 6 + [16] * 6
Y = [61.9, 65.6, 80.9, 78.0, 89.7, 93.8, 72.1, 67.3, 80.1, 81.4, 77.8, 74.8,
     66.4, 68.2, 68.9, 66.0, 60.2, 57.9]

# R: summary(rsm(...))$coefficients[, 4] and confint(...) in coded units
R_CODED = {
    "chem": {
        "Intercept": (2.4568737674531445e-12, 79.086826754038398, 84.645600306176007),
        "Time": (0.39775299993566604, -1.4746605285172947, 3.3397421558430107),
        "Temp": (0.59509614649634957, -1.8294891076327429, 2.9849135767275627),
        "Time*Temp": (0.93459738498651679, -3.2790397513631668, 3.5290397513631944),
        "Time^2": (0.26306355754305949, -3.8140211235158938, 1.1976957385892437),
        "Temp^2": (0.4155263212752901, -3.4389078393040591, 1.5728090228010774),
    },
    "codata": {
        "Intercept": (3.6528646368513272e-16, 75.73351064724703, 81.533156019419707),
        "Ethanol": (5.9880976586948058e-05, 2.8033683687319453, 5.9799649646013631),
        "AF": (6.8947820659521223e-07, -8.4466316312680494, -5.2700350353986316),
        "Ethanol*AF": (3.0465931206789326e-07, -11.007760194635505, -7.1172398053644557),
        "Ethanol^2": (0.00349261502026633, -7.3260133495980737, -1.8239866504019018),
        "AF^2": (0.0067404051255382583, -6.8760133495980718, -1.3739866504018976),
    },
}
# R: the natural-unit fit's p-values (lm on the natural columns)
R_NATURAL_P = {
    "chem": {"Intercept": 0.41917260089182651, "Time": 0.53638919999372148, "Temp": 0.44899297301181651,
             "Time*Temp": 0.93459738498616707, "Time^2": 0.26306355754314981, "Temp^2": 0.41552632127562539},
    "codata": {"Intercept": 0.0031963251217639924, "Ethanol": 1.183191031369354e-07,
               "AF": 0.003924959374757505, "Ethanol*AF": 3.0465931206785726e-07,
               "Ethanol^2": 0.0034926150202665568, "AF^2": 0.0067404051255376685},
}


def _data(case):
    if case == "chem":
        return pd.DataFrame(CHEM, columns=["Time", "Temp", "Yield"]), ["Time", "Temp"], "Yield", CHEM_CODING
    return (pd.DataFrame({"Ethanol": ETHANOL, "AF": AF, "y": Y}), ["Ethanol", "AF"], "y", CODATA_CODING)


def _fit(case, **options):
    d, factors, response, coding = _data(case)
    return surrogate.fit(d, factors, response, coding=coding, **options)


def _columns(case, coded: bool) -> tuple[np.ndarray, np.ndarray]:
    """The full quadratic's model matrix (rsm's term order) and the response, worked out here."""
    d, (a, b), response, coding = _data(case)
    x1, x2 = d[a].to_numpy(float), d[b].to_numpy(float)
    if coded:
        x1 = (x1 - np.mean(coding[a])) / (0.5 * np.ptp(coding[a]))
        x2 = (x2 - np.mean(coding[b])) / (0.5 * np.ptp(coding[b]))
    X = np.column_stack([np.ones_like(x1), x1, x2, x1 * x2, x1 ** 2, x2 ** 2])
    return X, d[response].to_numpy(float)


@pytest.mark.parametrize("case", ["chem", "codata"])
def test_coded_p_values_and_intervals_are_rs_ms(case):
    c = _fit(case).coefficients
    assert list(c.index) == list(R_CODED[case])
    for term, (p, lo, hi) in R_CODED[case].items():
        assert c.loc[term, "p_value"] == pytest.approx(p, rel=1e-9), term
        assert c.loc[term, "ci_low"] == pytest.approx(lo, rel=1e-9, abs=1e-9), term
        assert c.loc[term, "ci_high"] == pytest.approx(hi, rel=1e-9, abs=1e-9), term


@pytest.mark.parametrize("case", ["chem", "codata"])
def test_natural_p_values_are_rs_ms(case):
    c = _fit(case).natural_coefficients
    for term, p in R_NATURAL_P[case].items():
        assert c.loc[term, "p_value"] == pytest.approx(p, rel=1e-7), term


@pytest.mark.parametrize("alpha", [0.05, 0.10, 0.01])
@pytest.mark.parametrize("case", ["chem", "codata"])
@pytest.mark.parametrize("units", ["coded", "natural"])
def test_p_values_and_intervals_are_statsmodels_at_any_level(case, alpha, units):
    rs = _fit(case, alpha=alpha)
    c = rs.coefficients if units == "coded" else rs.natural_coefficients
    X, y = _columns(case, units == "coded")
    res = OLS(y, X).fit()
    ci = res.conf_int(alpha=alpha)
    np.testing.assert_allclose(c["coef"], res.params, rtol=1e-9, atol=1e-9 * np.abs(res.params).max())
    np.testing.assert_allclose(c["p_value"], res.pvalues, rtol=1e-7)
    scale = np.abs(ci).max()
    np.testing.assert_allclose(c["ci_low"], ci[:, 0], rtol=1e-9, atol=1e-11 * scale)
    np.testing.assert_allclose(c["ci_high"], ci[:, 1], rtol=1e-9, atol=1e-11 * scale)


def test_a_wider_level_gives_a_wider_interval_by_the_t_quantiles_ratio():
    # the half-width is t(1 - alpha/2, df) * SE: between 90 % and 99 % the ratio is fixed by df alone
    from scipy import stats

    c90, c99 = _fit("codata", alpha=0.10).coefficients, _fit("codata", alpha=0.01).coefficients
    df = len(Y) - 6
    ratio = stats.t.ppf(0.995, df) / stats.t.ppf(0.95, df)
    np.testing.assert_allclose((c99.ci_high - c99.ci_low) / (c90.ci_high - c90.ci_low), ratio, rtol=1e-12)
