"""Validation numbers and the adequacy verdict against recomputation here, on both sides of each threshold.

The thresholds are the documented ones (docs/surrogate.md, ADEQUACY_THRESHOLDS):
predicted R² >= 0.80, adjusted minus predicted R² <= 0.20, held-out RMSE <= 5 %
and largest held-out error <= 15 % of the fitted response range. The
statistics are recomputed with plain numpy least squares (hat matrix, PRESS).
"""

from __future__ import annotations

import itertools

import numpy as np
import pandas as pd
import pytest

import surrogate
from surrogate_cases import HOBM_CODING, face_centred_ccd, hobm_truth

FACTORS = list(HOBM_CODING)


@pytest.fixture(scope="module")
def exact():
    """An exact quadratic on a face-centred CCD: the fitted response range is the data's."""
    d = face_centred_ccd(HOBM_CODING, centre=2)
    d["y"] = hobm_truth(d.friction, d.mass, d.acceleration)
    return d, surrogate.fit(d, FACTORS, "y", coding=HOBM_CODING)


def _held_out(n=20, seed=4):
    rng = np.random.default_rng(seed)
    v = pd.DataFrame({f: rng.uniform(*HOBM_CODING[f], n) for f in FACTORS})
    v["y"] = hobm_truth(v.friction, v.mass, v.acceleration)
    return v


def _validate(rs, v):
    import copy

    rs = copy.deepcopy(rs)
    return rs, rs.validate(v)


def test_error_percentages_are_of_the_fitted_response_range(exact):
    d, rs = exact
    span = d.y.max() - d.y.min()
    v = _held_out()
    err = np.linspace(-1.0, 2.0, len(v))
    v["y"] = v.y + err
    _, out = _validate(rs, v)
    rmse = np.sqrt(np.mean(err**2))
    assert out["rmse"] == pytest.approx(rmse, rel=1e-9)
    assert out["rmse_pct_of_range"] == pytest.approx(100 * rmse / span, rel=1e-9)
    assert out["max_abs_error"] == pytest.approx(2.0, rel=1e-9)
    assert out["max_abs_error_pct_of_range"] == pytest.approx(100 * 2.0 / span, rel=1e-9)
    assert out["mean_abs_error"] == pytest.approx(np.mean(np.abs(err)), rel=1e-9)
    sst = np.sum((v.y - v.y.mean()) ** 2)
    assert out["r2"] == pytest.approx(1 - np.sum(err**2) / sst, rel=1e-9)


@pytest.mark.parametrize("pct, verdict", [(4.9, "adequate"), (5.1, "NOT adequate")])
def test_validation_rmse_threshold_is_5_percent_of_the_range(exact, pct, verdict):
    d, rs = exact
    span = d.y.max() - d.y.min()
    v = _held_out()
    e = pct / 100 * span
    v["y"] = v.y + np.where(np.arange(len(v)) % 2 == 0, e, -e)  # RMSE = max error = e
    rs, out = _validate(rs, v)
    assert out["rmse_pct_of_range"] == pytest.approx(pct, rel=1e-9)
    assert rs.adequacy.startswith(verdict + ":" if verdict == "NOT adequate" else verdict)
    if verdict == "NOT adequate":
        assert f"validation RMSE is {pct:.1f}% of the response range (> 5%)" in rs.adequacy
    else:
        assert f"validation RMSE {pct:.1f}%" in rs.adequacy


@pytest.mark.parametrize("pct, verdict", [(14.9, "adequate"), (15.1, "NOT adequate")])
def test_largest_validation_error_threshold_is_15_percent_of_the_range(exact, pct, verdict):
    d, rs = exact
    span = d.y.max() - d.y.min()
    v = _held_out(n=40)
    v.loc[7, "y"] += pct / 100 * span  # one bad point: RMSE = pct / sqrt(40) < 5 %
    rs, out = _validate(rs, v)
    assert out["rmse_pct_of_range"] == pytest.approx(pct / np.sqrt(40), rel=1e-9)
    assert out["max_abs_error_pct_of_range"] == pytest.approx(pct, rel=1e-9)
    if verdict == "NOT adequate":
        assert rs.adequacy == (f"NOT adequate: largest validation error is {pct:.1f}% of the response "
                               "range (> 15%)")
    else:
        assert rs.adequacy.startswith("adequate: ")


def _press_r2(d, y):
    """Predicted R² from the hat matrix of the full quadratic (numpy only)."""
    x = np.column_stack([(d[f] - sum(HOBM_CODING[f]) / 2) / (np.diff(HOBM_CODING[f])[0] / 2) for f in FACTORS])
    cols = [np.ones(len(d))] + [x[:, i] for i in range(3)]
    cols += [x[:, i] * x[:, j] for i, j in itertools.combinations(range(3), 2)] + [x[:, i] ** 2 for i in range(3)]
    X = np.column_stack(cols)
    H = X @ np.linalg.pinv(X)
    e = y - H @ y
    press = np.sum((e / (1 - np.diag(H))) ** 2)
    sst = np.sum((y - y.mean()) ** 2)
    n, p = X.shape
    adj = 1 - (np.sum(e**2) / (n - p)) / (sst / (n - 1))
    return 1 - press / sst, adj


@pytest.mark.parametrize("noise", [0.5, 3.0, 6.0, 9.0, 14.0])
def test_predicted_r2_is_press_and_the_verdict_follows_the_thresholds(noise):
    d = face_centred_ccd(HOBM_CODING, centre=3)
    rng = np.random.default_rng(17)
    y = hobm_truth(d.friction, d.mass, d.acceleration) + noise * rng.standard_normal(len(d))
    d["y"] = y
    rs = surrogate.fit(d, FACTORS, "y", coding=HOBM_CODING)
    pred, adj = _press_r2(d, np.asarray(y))
    assert rs.stats["pred_r2"] == pytest.approx(pred, rel=1e-9, abs=1e-12)
    assert rs.stats["adj_r2"] == pytest.approx(adj, rel=1e-9)
    low, gap = pred < 0.80, adj - pred > 0.20
    text = rs.adequacy
    assert text.startswith("NOT adequate") == (low or gap), (pred, adj, text)
    assert ("predicted R² = " in text and "< 0.80" in text) == low
    assert ("exceeds predicted R²" in text) == gap


def test_the_noise_levels_reach_both_sides_of_the_predicted_r2_threshold():
    preds = []
    for noise in (0.5, 14.0):
        d = face_centred_ccd(HOBM_CODING, centre=3)
        rng = np.random.default_rng(17)
        y = np.asarray(hobm_truth(d.friction, d.mass, d.acceleration) + noise * rng.standard_normal(len(d)))
        preds.append(_press_r2(d, y)[0])
    assert preds[0] > 0.8 > preds[1]
