"""Canonical analysis with rsm's threshold, canonical path, steepest ascent and ridge analysis.

Outside truths: R 4.2.2 / rsm 2.10.6 (rsm_reference/r_values_chem_codata.csv for
codata's ``canonical()`` at the default threshold and at 0; rsm_output_chemreact.txt
for ChemReact1's steepest-ascent path, printed to 3 decimals), copied as literals;
and the defining property of ridge analysis (the best prediction on each sphere).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import surrogate
from surrogate.errors import SurrogateError

ETHANOL = [0.1, 0.1, 0.2, 0.2, 0.3, 0.3] * 3
AF = [14] * 6 + [15] * 6 + [16] * 6
Y = [61.9, 65.6, 80.9, 78.0, 89.7, 93.8, 72.1, 67.3, 80.1, 81.4, 77.8, 74.8,
     66.4, 68.2, 68.9, 66.0, 60.2, 57.9]


@pytest.fixture(scope="module")
def codata():
    d = pd.DataFrame({"Ethanol": ETHANOL, "AF": AF, "y": Y})
    return surrogate.fit(d, ["Ethanol", "AF"], "y", coding={"Ethanol": (0.1, 0.3), "AF": (14, 16)})


@pytest.fixture(scope="module")
def chem1():
    d = pd.DataFrame({"Time": [80, 80, 90, 90, 85, 85, 85], "Temp": [170, 180, 170, 180, 175, 175, 175],
                      "Yield": [80.5, 81.5, 82.0, 83.5, 83.9, 84.3, 84.0]})
    return surrogate.fit(d, ["Time", "Temp"], "Yield", coding={"Time": (80, 90), "Temp": (170, 180)},
                         model="first-order")


def _same_up_to_sign(a, b, tol):
    a, b = np.asarray(a), np.asarray(b)
    assert min(np.max(np.abs(a - b)), np.max(np.abs(a + b))) < tol


def test_codata_default_threshold_moves_the_point_like_rsm(codata):
    can = codata.canonical()
    assert can.threshold == pytest.approx(0.1 * 8.8868327677466574, rel=1e-12)
    assert can.stationary["Ethanol"] == pytest.approx(0.19369734238015202, abs=1e-11)
    assert can.stationary["AF"] == pytest.approx(14.940025366843258, abs=1e-10)
    assert can.stationary_coded.to_numpy() == pytest.approx([-0.063026576198480094, -0.059974633156742452],
                                                            abs=1e-11)
    assert can.eigenvalues == pytest.approx([0.0, -8.8868327677466574], abs=1e-11)
    _same_up_to_sign(can.eigenvectors["v1"], [-0.68934966831441979, 0.72442876447225613], 1e-11)
    _same_up_to_sign(can.eigenvectors["v2"], [0.72442876447225613, 0.68934966831441979], 1e-11)
    assert can.predicted == pytest.approx(78.700600489297528, abs=1e-9)
    assert can.kind == "rising ridge" and can.inside


@pytest.mark.parametrize("threshold", [0, 1e-4])
def test_codata_exact_point_like_rsm(codata, threshold):
    can = codata.canonical(threshold=threshold)
    assert can.stationary["Ethanol"] == pytest.approx(-1.2813865035485734, abs=1e-10)
    assert can.stationary["AF"] == pytest.approx(30.441493157667427, abs=1e-9)
    assert can.eigenvalues == pytest.approx([0.18683276774668345, -8.8868327677466574], abs=1e-11)
    assert can.predicted == pytest.approx(-6.8468989269217673, abs=1e-8)
    assert can.kind == "saddle" and not can.inside
    # the stored record of the fit is the exact analysis, and stays a dict
    assert codata.canonical["stationary_natural"]["AF"] == pytest.approx(can.stationary["AF"], abs=1e-9)


def test_steepest_ascent_of_chemreact1_equals_rsm(chem1):
    path = chem1.steepest([0.0, 0.5, 1.0])
    # rsm: direction at radius 1 (0.8137335, 0.5812382), increments 4.068667, 2.906191
    assert path[["Time_coded", "Temp_coded"]].iloc[2].to_numpy() == pytest.approx([0.8137335, 0.5812382], abs=6e-8)
    assert path["Time"].iloc[2] - 85 == pytest.approx(4.068667, abs=6e-7)
    assert path["Temp"].iloc[2] - 175 == pytest.approx(2.906191, abs=6e-7)
    # the printed path: x rounded to 3 decimals, yhat 82.814, 83.352, 83.890
    assert np.round(path["Time_coded"], 3).tolist() == [0.0, 0.407, 0.814]
    assert np.round(path["Temp_coded"], 3).tolist() == [0.0, 0.291, 0.581]
    assert np.round(path["yhat"], 3).tolist() == [82.814, 83.352, 83.890]
    down = chem1.steepest([1.0], ascent=False)
    assert down[["Time_coded", "Temp_coded"]].iloc[0].to_numpy() == pytest.approx([-0.8137335, -0.5812382], abs=6e-8)


@pytest.mark.parametrize("ascent", [True, False])
def test_ridge_gives_the_best_prediction_on_each_circle(codata, ascent):
    radii = [0.25, 0.5, 1.0, 1.5]
    path = codata.ridge(radii, ascent=ascent)
    theta = np.linspace(0, 2 * np.pi, 20001)
    for R, row in zip(radii, path.itertuples()):
        x = np.array([row.Ethanol_coded, row.AF_coded])
        assert np.hypot(*x) == pytest.approx(R, abs=1e-12)
        ring = codata.predict(Ethanol=0.2 + 0.1 * R * np.cos(theta), AF=15 + R * np.sin(theta))
        best = ring.max() if ascent else ring.min()
        assert (row.yhat >= best - 1e-9) if ascent else (row.yhat <= best + 1e-9)


def test_canonical_path_runs_along_an_eigenvector(codata):
    p = codata.canonical_path([-1.0, 0.0, 2.0])
    can = codata.canonical()
    assert p.loc[1, ["Ethanol", "AF"]].to_numpy(dtype=float) == pytest.approx(can.stationary.to_numpy(), abs=1e-12)
    step = p.loc[2, ["Ethanol_coded", "AF_coded"]].to_numpy(dtype=float) - p.loc[1, ["Ethanol_coded", "AF_coded"]].to_numpy(dtype=float)
    assert step / 2 == pytest.approx(can.eigenvectors["v1"].to_numpy(), abs=1e-12)
    assert p.yhat.to_numpy() == pytest.approx(codata.predict(Ethanol=p.Ethanol, AF=p.AF), abs=1e-12)


def test_bad_threshold_is_refused(codata):
    with pytest.raises(SurrogateError, match="threshold 100 is greater than the largest"):
        codata.canonical(threshold=100)
    with pytest.raises(SurrogateError, match="which must be 1..2"):
        codata.canonical_path([0.0], which=3)
