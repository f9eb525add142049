"""Shared data of the surrogate tests: a published textbook example and a HOBM-like surface.

A uniquely named module (not conftest) so that test modules can import it whatever
other conftest.py files pytest has loaded.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

# Montgomery, Design and Analysis of Experiments (8th ed., Wiley 2013), Example 11.2,
# Table 11.6: chemical process yield, central composite design in time (min) and
# temperature (deg F), coded x1 = (time - 85)/5, x2 = (temp - 175)/5, axial at
# +-1.414, five centre points.
TIME_CODED = [-1, -1, 1, 1, 0, 0, 0, 0, 0, 1.414, -1.414, 0, 0]
TEMP_CODED = [-1, 1, -1, 1, 0, 0, 0, 0, 0, 0, 0, 1.414, -1.414]
YIELD = [76.5, 77.0, 78.0, 79.5, 79.9, 80.3, 80.0, 79.7, 79.8, 78.4, 75.6, 78.5, 77.0]


HOBM_CODING = {"friction": (0.0, 20.0), "mass": (10.0, 50.0), "acceleration": (0.5, 3.0)}


def hobm_truth(friction, mass, acceleration):
    """A smooth effort-like surface [N]: drag rises with friction, inertia with mass*acceleration."""
    f = np.asarray(friction, float)
    m = np.asarray(mass, float)
    a = np.asarray(acceleration, float)
    return 40 + 2.0 * f + 0.9 * m * a + 9.0 * a + 0.12 * (f - 8.0) ** 2 + 0.004 * m ** 2


def face_centred_ccd(coding: dict, centre: int = 3) -> pd.DataFrame:
    """Face-centred CCD (alpha = 1) in natural units, ``centre`` centre points."""
    k = len(coding)
    pts = [np.array(p) for p in np.ndindex(*([2] * k))]
    coded = [2 * p - 1 for p in pts]
    for i in range(k):
        for s in (-1, 1):
            e = np.zeros(k)
            e[i] = s
            coded.append(e)
    coded += [np.zeros(k)] * centre
    coded = np.array(coded, float)
    names = list(coding)
    lo = np.array([coding[n][0] for n in names])
    hi = np.array([coding[n][1] for n in names])
    return pd.DataFrame((lo + hi) / 2 + (hi - lo) / 2 * coded, columns=names)


def hobm_effort(friction, mass, acceleration):
    """:func:`hobm_truth` plus what a quadratic cannot follow (a wiggle and a three-factor
    interaction), as a deterministic simulator would give [N]."""
    f = np.asarray(friction, float)
    m = np.asarray(mass, float)
    a = np.asarray(acceleration, float)
    return hobm_truth(f, m, a) + 1.5 * np.sin(2.0 * a) + 0.004 * (f - 10) * (m - 30) * (a - 1.75)


def quadratic_columns(d: pd.DataFrame, coding: dict) -> np.ndarray:
    """Full quadratic model matrix in coded units: 1, x_i, x_i x_j (i < j), x_i^2."""
    import itertools

    names = list(coding)
    x = np.column_stack([(np.asarray(d[n], float) - sum(coding[n]) / 2) / ((coding[n][1] - coding[n][0]) / 2)
                         for n in names])
    k = len(names)
    cols = [np.ones(len(d))] + [x[:, i] for i in range(k)]
    cols += [x[:, i] * x[:, j] for i, j in itertools.combinations(range(k), 2)]
    cols += [x[:, i] ** 2 for i in range(k)]
    return np.column_stack(cols)


def lstsq_quadratic(d: pd.DataFrame, coding: dict, response):
    """Least-squares full quadratic fitted with numpy to ``response(*factors)`` on ``d``; returns its predictor."""
    names = list(coding)
    y = response(*(d[n] for n in names))
    beta = np.linalg.lstsq(quadratic_columns(d, coding), np.asarray(y, float), rcond=None)[0]
    return lambda new: quadratic_columns(new, coding) @ beta


#: the two-factor GP cases (tests/surrogate/test_gp_fit_direct.py, test_gp_hyperparameter_subset.py)
GP_CODING = {"a": (0.0, 2.0), "b": (-1.0, 3.0)}


def gp_data(n: int, seed: int) -> pd.DataFrame:
    """``n`` uniform runs of a smooth two-factor response over :data:`GP_CODING`."""
    rng = np.random.default_rng(seed)
    a, b = rng.uniform(*GP_CODING["a"], n), rng.uniform(*GP_CODING["b"], n)
    return pd.DataFrame({"a": a, "b": b, "y": 50.0 + 8.0 * np.sin(2.0 * a) + 3.0 * b * a})


def gp_coded(data: pd.DataFrame) -> np.ndarray:
    """The runs' factors in coded units ([-1, 1] over :data:`GP_CODING`), columns a, b."""
    return np.column_stack([(data[f].to_numpy() - np.mean(GP_CODING[f])) / (0.5 * np.ptp(GP_CODING[f]))
                            for f in ("a", "b")])
