"""The API as people call it: 2-D arrays in factor order, named intervals, coding as text.

Outside truths: the exact quadratic ``hobm_truth`` (a quadratic fitted to it
reproduces it), statsmodels' ``get_prediction`` for the intervals, and a GP's
interpolation of its own training runs.
"""

from __future__ import annotations

import dataclasses
import pickle

import numpy as np
import pandas as pd
import pytest
import statsmodels.api as sm

import surrogate
from surrogate.errors import SurrogateError
from surrogate_cases import HOBM_CODING, face_centred_ccd, hobm_effort, hobm_truth, quadratic_columns

NAMES = list(HOBM_CODING)


@pytest.fixture(scope="module")
def design():
    d = face_centred_ccd(HOBM_CODING, centre=1)
    d["exact"] = hobm_truth(d.friction, d.mass, d.acceleration)
    d["effort"] = hobm_effort(d.friction, d.mass, d.acceleration)
    return d


@pytest.fixture(scope="module")
def points():
    rng = np.random.default_rng(7)
    lo = np.array([v[0] for v in HOBM_CODING.values()])
    hi = np.array([v[1] for v in HOBM_CODING.values()])
    return pd.DataFrame(lo + (hi - lo) * rng.random((9, 3)), columns=NAMES)


def test_predict_takes_a_2d_array_in_factor_order(design, points):
    rs = surrogate.fit(design, NAMES, "exact", coding=HOBM_CODING)
    X = points[NAMES].to_numpy()
    np.testing.assert_allclose(rs.predict(X), hobm_truth(*X.T), rtol=1e-10)
    np.testing.assert_allclose(rs.predict(X.tolist()), hobm_truth(*X.T), rtol=1e-10)
    # the columns are taken in rs.factors order, not by name: reversed columns are other points
    assert not np.allclose(rs.predict(X[:, ::-1]), hobm_truth(*X.T))


def test_std_and_interval_take_a_2d_array(design, points):
    rs = surrogate.fit(design, NAMES, "effort", coding=HOBM_CODING)
    X = points[NAMES].to_numpy()
    ols = sm.OLS(design.effort.to_numpy(), quadratic_columns(design, HOBM_CODING)).fit()
    frame = ols.get_prediction(quadratic_columns(points, HOBM_CODING)).summary_frame(alpha=0.05)
    np.testing.assert_allclose(rs.predict_std(X), frame["mean_se"], rtol=1e-9)
    iv = rs.predict_interval(X, kind="prediction", level=0.95)
    np.testing.assert_allclose(iv.low, frame["obs_ci_lower"], rtol=1e-9)
    np.testing.assert_allclose(iv.high, frame["obs_ci_upper"], rtol=1e-9)
    np.testing.assert_allclose(iv.predicted, frame["mean"], rtol=1e-9)


def test_gp_takes_a_2d_array(design):
    gp = surrogate.fit(design, NAMES, "effort", kind="gp", coding=HOBM_CODING, restarts=1)
    X = design[NAMES].to_numpy()
    # a GP with a tiny nugget interpolates its training runs
    np.testing.assert_allclose(gp.predict(X), design.effort, rtol=1e-5)
    assert np.all(gp.predict_std(X) < 1e-2 * design.effort.std())
    lo, hi = gp.predict_interval(X)
    assert np.all(lo <= design.effort.to_numpy() + 1e-6) and np.all(design.effort.to_numpy() <= hi + 1e-6)


@pytest.mark.parametrize("bad, shape", [(np.zeros((4, 2)), "(4, 2)"), (np.zeros(3), "(3,)"),
                                        (np.zeros((2, 3, 1)), "(2, 3, 1)")])
def test_a_wrong_array_shape_is_one_line(design, bad, shape):
    rs = surrogate.fit(design, NAMES, "exact", coding=HOBM_CODING)
    for call in (rs.predict, rs.predict_std, rs.predict_interval):
        with pytest.raises(SurrogateError) as err:
            call(bad)
        msg = str(err.value)
        assert "\n" not in msg and f"got shape {shape}" in msg and "(n, 3)" in msg
        assert "['friction', 'mass', 'acceleration']" in msg
    with pytest.raises(SurrogateError, match="2-D numeric array"):
        rs.predict(np.array([["a", "b", "c"]]))


def test_predict_interval_is_a_named_pair_that_unpacks_as_before(design):
    rs = surrogate.fit(design, NAMES, "effort", coding=HOBM_CODING)
    iv = rs.predict_interval(design, kind="confidence", level=0.9)
    lo, hi = iv
    assert len(iv) == 2 and isinstance(iv, tuple)
    assert lo is iv.low is iv[0] and hi is iv.high is iv[1]
    assert (iv.kind, iv.level) == ("confidence", 0.9)
    np.testing.assert_array_equal(iv.predicted, rs.predict(design))
    # symmetric t interval about the prediction (no transform): the mean is its middle
    np.testing.assert_allclose((iv.low + iv.high) / 2, iv.predicted, rtol=1e-12)
    assert iv._asdict()["high"] is hi and "predicted=" in repr(iv)
    back = pickle.loads(pickle.dumps(iv))
    np.testing.assert_array_equal(back.low, lo) and np.testing.assert_array_equal(back.predicted, iv.predicted)
    with pytest.raises(AttributeError):
        iv.low = 0.0


def test_outcome_is_an_alias_of_status_not_a_field(design):
    rs = surrogate.fit(design, NAMES, "effort", coding=HOBM_CODING)
    inside = rs.limit("acceleration", 120.0, friction=10.0, mass=30.0)
    assert inside.outcome == inside.status == "inside"
    names = [f.name for f in dataclasses.fields(inside)]
    assert "outcome" not in names and "status" in names
    assert "outcome" not in dataclasses.asdict(inside) and repr(inside).count("'inside'") == 1
    # outside the design range the alias keeps the inner status, and the repr shows it
    out = rs.limit("acceleration", 120.0, friction=25.0, mass=30.0)
    assert out.status == "extrapolation" and out.outcome in ("inside", "all_feasible", "none_feasible")
    assert f"outcome={out.outcome!r}" in repr(out)
    grid = rs.limit("acceleration", 120.0, friction=np.array([10.0, 25.0]), mass=30.0)
    assert list(grid.status) == ["inside", "extrapolation"] and grid.outcome[0] == "inside"
    for res in (rs.window("friction", 120.0, mass=30.0, acceleration=1.0),
                rs.optimum("friction", mass=30.0, acceleration=1.0)):
        assert res.outcome == res.status and "outcome" not in [f.name for f in dataclasses.fields(res)]


def test_coding_accepts_the_cli_text(design):
    text = "friction=0:20,mass=10:50,acceleration=0.5:3"
    a = surrogate.fit(design, NAMES, "effort", coding=text)
    b = surrogate.fit(design, NAMES, "effort", coding=HOBM_CODING)
    assert a.coding == b.coding == {k: (float(lo), float(hi)) for k, (lo, hi) in HOBM_CODING.items()}
    np.testing.assert_array_equal(a.params, b.params)
    gp = surrogate.fit(design, NAMES, "effort", kind="gp", coding=text, restarts=0)
    assert gp.coding == a.coding
    for bad, needle in (("friction=0:20,mass=10", "'mass=10' must look like name=low:high"),
                        ("friction=0:x,mass=10:50,acceleration=0.5:3", "low and high must be numbers"),
                        ("friction=0:20,friction=1:2", "gives factor 'friction' twice"),
                        ("friction=0:20,mass=10:50", "coding lacks factor 'acceleration'")):
        with pytest.raises(SurrogateError, match=needle):
            surrogate.fit(design, NAMES, "effort", coding=bad)
