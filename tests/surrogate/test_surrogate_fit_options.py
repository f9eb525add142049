"""Deterministic lack of fit, transforms, hierarchical reduction, validation and adequacy."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import surrogate
from surrogate_cases import HOBM_CODING, face_centred_ccd, hobm_effort, hobm_truth, lstsq_quadratic
from doe.errors import SurrogateError


def test_deterministic_replicates_say_lack_of_fit_not_estimable(hobm_fit):
    note = hobm_fit.stats["lack_of_fit_note"]
    assert hobm_fit.stats["lack_of_fit"] is None
    assert "not estimable" in note and "pure error is zero" in note and "held-out" in note
    assert "Lack of fit" not in hobm_fit.anova.index
    # the quadratic is not exact: a residual exists, only the replicates agree
    assert hobm_fit.stats["rmse"] > 0.1
    text = hobm_fit.summary()
    assert "Lack of fit is not estimable" in text and "validation" in text


def test_exact_quadratic_is_recovered():
    d = face_centred_ccd(HOBM_CODING, centre=1)
    d["y"] = hobm_truth(d.friction, d.mass, d.acceleration)
    rs = surrogate.fit(d, list(HOBM_CODING), "y", coding=HOBM_CODING)
    c = rs.natural_coefficients["coef"]
    # truth: 40 + 2 f + 0.9 m a + 9 a + 0.12 (f - 8)^2 + 0.004 m^2
    assert c["friction"] == pytest.approx(2.0 - 0.12 * 16, abs=1e-9)
    assert c["mass*acceleration"] == pytest.approx(0.9, abs=1e-10)
    assert c["friction^2"] == pytest.approx(0.12, abs=1e-11)
    assert c["Intercept"] == pytest.approx(40 + 0.12 * 64, abs=1e-8)
    assert rs.stats["r2"] == pytest.approx(1.0, abs=1e-12)


def test_validation_and_adequacy_verdicts(hobm_fit):
    rng = np.random.default_rng(3)
    v = pd.DataFrame({f: rng.uniform(*HOBM_CODING[f], 20) for f in HOBM_CODING})
    v["peak_force"] = hobm_effort(v.friction, v.mass, v.acceleration)
    v.loc[3, "peak_force"] = np.nan  # a failed run
    import copy

    rs = copy.deepcopy(hobm_fit)
    out = rs.validate(v)
    # the reference prediction is an independent least-squares quadratic (numpy), not rs.predict
    err = v.peak_force - lstsq_quadratic(face_centred_ccd(HOBM_CODING, centre=3), HOBM_CODING, hobm_effort)(v)
    assert out["n"] == 19 and out["n_dropped"] == 1
    assert out["rmse"] == pytest.approx(float(np.sqrt(np.nanmean(err ** 2))))
    assert out["max_abs_error"] == pytest.approx(float(np.nanmax(np.abs(err))))
    assert rs.adequacy.startswith("adequate")
    assert "Validation on held-out runs (n = 19" in rs.summary()
    # a surface far from the held-out truth is declared inadequate, with the reason
    v2 = v.assign(peak_force=v.peak_force + 40 * np.sin(v.friction))
    rs.validate(v2)
    assert rs.adequacy.startswith("NOT adequate: validation RMSE is")


def test_log_transform_recovers_an_exponential_response():
    d = face_centred_ccd(HOBM_CODING, centre=1)
    d["y"] = np.exp(0.1 + 0.05 * d.friction + 0.2 * d.acceleration - 0.01 * d.acceleration ** 2)
    rs = surrogate.fit(d, list(HOBM_CODING), "y", coding=HOBM_CODING, transform="log")
    assert rs.predict(friction=5.0, mass=20.0, acceleration=1.0) == pytest.approx(
        np.exp(0.1 + 0.25 + 0.2 - 0.01), rel=1e-10)
    # log y = 0.35 + 0.2 a - 0.01 a^2 at friction 5: y = 2 where 0.01 a^2 - 0.2 a + (ln 2 - 0.35) = 0
    r = rs.limit("acceleration", 2.0, friction=5.0, mass=20.0)
    root = (0.2 - np.sqrt(0.04 - 0.04 * (np.log(2.0) - 0.35))) / 0.02
    assert r.status == "inside"
    assert float(r.value) == pytest.approx(root, rel=1e-9)
    assert float(r.predicted) == pytest.approx(2.0, rel=1e-9)
    # y(3) = exp(0.86) = 2.36 < 2.5: the whole acceleration range meets 2.5, the limit is its top
    r = rs.limit("acceleration", 2.5, friction=5.0, mass=20.0)
    assert r.status == "all_feasible" and float(r.value) == 3.0
    assert float(r.predicted) == pytest.approx(np.exp(0.86), rel=1e-9)
    assert "natural log" in rs.summary()


def test_boxcox_finds_the_generating_power():
    """y = q^2 with q an exact quadratic: the Box-Cox lambda making the model exact is 0.5."""
    d = face_centred_ccd(HOBM_CODING, centre=1)
    q = 3.0 + 0.1 * d.friction + 0.5 * d.acceleration + 0.02 * d.mass
    rng = np.random.default_rng(11)
    d["y"] = (q * (1 + rng.normal(0, 1e-4, len(d)))) ** 2
    rs = surrogate.fit(d, list(HOBM_CODING), "y", coding=HOBM_CODING, transform="boxcox")
    assert rs.boxcox_lambda == pytest.approx(0.5, abs=0.02)
    assert "Box-Cox, lambda = " in rs.summary()
    lo, hi = rs.predict_interval(friction=5.0, mass=20.0, acceleration=1.0)
    assert lo < rs.predict(friction=5.0, mass=20.0, acceleration=1.0) < hi


def test_hierarchical_reduction_keeps_contained_main_effects():
    d = face_centred_ccd(HOBM_CODING, centre=2)
    rng = np.random.default_rng(5)
    # mass enters only through mass*acceleration: its main effect must stay anyway
    d["y"] = (50 + 3 * d.friction + 0.8 * d.mass * d.acceleration
              + 0.2 * d.friction ** 2 + rng.normal(0, 0.3, len(d)))
    rs = surrogate.fit(d, list(HOBM_CODING), "y", coding={"friction": (0, 20), "mass": (10, 50),
                                                          "acceleration": (0.5, 3.0)}, reduce=True)
    assert "mass*acceleration" in rs.terms and "mass" in rs.terms and "acceleration" in rs.terms
    assert "friction^2" in rs.terms
    removed = {r["term"] for r in rs.reduction["removed"]}
    assert {"friction*mass", "mass^2"} <= removed
    assert all(r["p_value"] > 0.05 for r in rs.reduction["removed"])
    assert "hierarchical backward elimination" in rs.summary()


def test_default_coding_is_the_data_range_and_said_so(chem_react):
    rs = surrogate.fit(chem_react, ["Time", "Temp"], "Yield")
    assert rs.coding["Time"] == (77.93, 92.07)
    assert "the data's min and max" in rs.summary()


def test_user_mistakes(chem_react):
    with pytest.raises(SurrogateError, match="column 'time' not in the data"):
        surrogate.fit(chem_react, ["time", "Temp"], "Yield")
    with pytest.raises(SurrogateError, match=r"coding of 'Time' needs finite low < high, got \(90, 80\)"):
        surrogate.fit(chem_react, ["Time", "Temp"], "Yield", coding={"Time": (90, 80), "Temp": (170, 180)})
    with pytest.raises(SurrogateError, match="transform must be"):
        surrogate.fit(chem_react, ["Time", "Temp"], "Yield", transform="sqrt")
    with pytest.raises(SurrogateError, match="cannot fit a 2-factor quadratic"):
        surrogate.fit(chem_react.head(6), ["Time", "Temp"], "Yield")
    two_level = pd.DataFrame({"a": [0, 0, 1, 1, 0, 1, 0, 1], "b": [0, 1, 0, 1, 0, 1, 1, 0],
                              "y": [1, 2, 3, 4, 1.1, 4.2, 2.1, 2.9]})
    with pytest.raises(SurrogateError, match="a\\^2 needs at least three levels of its factor, and the design has 2"):
        surrogate.fit(two_level, ["a", "b"], "y")


def test_text_in_a_numeric_column_is_reported(chem_react):
    d = chem_react.astype({"Temp": object})
    d.loc[2, "Temp"] = "hot"
    with pytest.raises(SurrogateError, match="column 'Temp' must be numeric, got 'hot' \\(row 2\\)"):
        surrogate.fit(d, ["Time", "Temp"], "Yield")


def test_failed_runs_are_dropped_and_counted(chem_react):
    d = chem_react.copy()
    d.loc[len(d)] = {"Time": 85.0, "Temp": 175.0, "Yield": np.nan}
    rs = surrogate.fit(d, ["Time", "Temp"], "Yield", coding={"Time": (80, 90), "Temp": (170, 180)})
    assert rs.stats["n"] == 13 and rs.stats["n_dropped"] == 1
    assert "1 dropped" in rs.summary()


def test_a_run_of_leverage_one_is_said_by_the_statistics_not_by_a_statsmodels_warning():
    """One run alone at its level pins a quadratic there (leverage 1): deleting it leaves a singular
    design. The fit must not let statsmodels' SingularMatrixWarning reach the terminal; PRESS
    (and so predicted R²) is then undefined, NaN."""
    import warnings

    import numpy as np
    import pandas as pd

    import surrogate

    # three levels for three coefficients: the fit passes through the mean of each level, so the
    # one run at x = 1 has leverage 1
    x = np.array([-1.0, -1.0, 0.0, 0.0, 1.0])
    df = pd.DataFrame({"x": x, "y": 1.0 + 2.0 * x + 3.0 * x ** 2 + np.array([0.1, -0.1, 0.05, -0.05, 0.0])})
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rs = surrogate.fit(df, ["x"], "y", coding={"x": (-1.0, 1.0)})
    assert not [w for w in caught if "rank-deficient" in str(w.message)], [str(w.message) for w in caught]
    assert np.isnan(rs.stats["press"]) and np.isnan(rs.stats["pred_r2"])
