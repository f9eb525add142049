"""Fixtures of the surrogate tests (data in surrogate_cases.py)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import surrogate
from surrogate_cases import TIME_CODED, TEMP_CODED, YIELD, HOBM_CODING, face_centred_ccd, hobm_effort


@pytest.fixture(scope="session")
def chem_react() -> pd.DataFrame:
    x1, x2 = np.array(TIME_CODED, float), np.array(TEMP_CODED, float)
    return pd.DataFrame({"Time": 85 + 5 * x1, "Temp": 175 + 5 * x2, "Yield": YIELD})


@pytest.fixture(scope="session")
def chem_fit(chem_react):
    return surrogate.fit(chem_react, ["Time", "Temp"], "Yield",
                         coding={"Time": (80, 90), "Temp": (170, 180)},
                         units={"Time": "min", "Temp": "degF"}, response_unit="%")


@pytest.fixture(scope="session")
def hobm_fit():
    """Deterministic 'simulation': identical centre points, so no pure error.

    Fitted with ``collapse_replicates=False`` (every run counted, the behaviour
    before identical runs were collapsed), which these tests pin down.
    """
    d = face_centred_ccd(HOBM_CODING, centre=3)
    d["peak_force"] = hobm_effort(d.friction, d.mass, d.acceleration)
    return surrogate.fit(d, list(HOBM_CODING), "peak_force", coding=HOBM_CODING,
                         units={"friction": "N*m*s/rad", "mass": "kg", "acceleration": "m/s^2"},
                         collapse_replicates=False)

