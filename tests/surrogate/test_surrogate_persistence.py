"""JSON round trip: a loaded surface predicts, bounds and inverts exactly like the fitted one."""

from __future__ import annotations

import copy
import json

import numpy as np
import pandas as pd
import pytest

import surrogate
from surrogate_cases import face_centred_ccd
from doe.errors import SurrogateError

KEYWORD_CODING = {"lambda": (0.0, 2.0), "class": (-1.0, 3.0), "mass flow": (5.0, 15.0)}


@pytest.fixture(scope="module")
def keyword_fit():
    d = face_centred_ccd(KEYWORD_CODING, centre=1)
    rng = np.random.default_rng(7)
    d["peak force"] = (50 + 3 * d["lambda"] - 2 * d["class"] + 0.5 * d["mass flow"]
                       + 1.5 * d["lambda"] ** 2 + 0.3 * d["class"] * d["mass flow"]
                       + rng.normal(0, 0.2, len(d)))
    return surrogate.fit(d, list(KEYWORD_CODING), "peak force", coding=KEYWORD_CODING)


def test_keyword_and_spaced_factor_names(keyword_fit):
    assert "lambda^2" in keyword_fit.terms and "class*mass flow" in keyword_fit.terms
    p = keyword_fit.predict(**{"lambda": 1.0, "class": 0.0, "mass flow": 10.0})
    assert np.isfinite(p)
    # truth at class 0, mass flow 10: 55 + 3 lambda + 1.5 lambda^2 = 60 at lambda = (-3 + sqrt(39)) / 3
    r = keyword_fit.limit("lambda", 60.0, **{"class": 0.0, "mass flow": 10.0})
    assert r.status == "inside"
    assert float(r.value) == pytest.approx((-3 + np.sqrt(39.0)) / 3, abs=0.02)  # noise sd 0.2 on y
    assert float(r.predicted) == pytest.approx(60.0, abs=1e-9)
    # 55 + 3 * 2 + 1.5 * 4 = 67 at the top of the range: a target above it is met everywhere
    r = keyword_fit.limit("lambda", 70.0, **{"class": 0.0, "mass flow": 10.0})
    assert r.status == "all_feasible" and float(r.value) == 2.0


def test_round_trip_identical(tmp_path, hobm_fit, keyword_fit):
    for rs in (copy.deepcopy(hobm_fit), copy.deepcopy(keyword_fit)):
        path = tmp_path / "s.json"
        rng = np.random.default_rng(2)
        held = pd.DataFrame({f: rng.uniform(*rs.coding[f], 5) for f in rs.factors})
        held[rs.response] = rs.predict(held) + rng.normal(0, 1.0, 5)
        rs.validate(held)
        rs.limit_check = [{"point": 1, "true_limit": 1.25, "error": 0.01}]
        rs.save(path)
        doc = json.loads(path.read_text())
        assert doc["format"] == surrogate.FORMAT_NAME and doc["version"] == surrogate.FORMAT_VERSION
        back = surrogate.load(path)
        rng = np.random.default_rng(1)
        pts = {f: rng.uniform(*rs.coding[f], 50) for f in rs.factors}
        assert np.array_equal(back.predict(**pts), rs.predict(**pts))
        for kind in ("confidence", "prediction"):
            a, b = back.predict_interval(kind=kind, **pts), rs.predict_interval(kind=kind, **pts)
            assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
        name = rs.factors[0]
        fixed = {f: pts[f] for f in rs.factors[1:]}
        assert np.array_equal(back.limit(name, 60.0, **fixed).value, rs.limit(name, 60.0, **fixed).value,
                              equal_nan=True)
        assert back.terms == rs.terms and back.units == rs.units and back.coding == rs.coding
        assert back.validation == rs.validation and back.limit_check == rs.limit_check
        pd.testing.assert_frame_equal(back.coefficients, rs.coefficients)
        pd.testing.assert_frame_equal(back.anova, rs.anova)
        assert back.summary() == rs.summary()
        assert back.adequacy == rs.adequacy


def test_bad_files_name_the_file(tmp_path):
    missing = tmp_path / "none.json"
    with pytest.raises(SurrogateError, match="none.json: surrogate file not found"):
        surrogate.load(missing)
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(SurrogateError, match="bad.json: not valid JSON"):
        surrogate.load(bad)
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"format": "something-else"}))
    with pytest.raises(SurrogateError, match="other.json: not a hobm-doe.response-surface file"):
        surrogate.load(other)
    cut = tmp_path / "cut.json"
    cut.write_text(json.dumps({"format": surrogate.FORMAT_NAME, "version": 1}))
    with pytest.raises(SurrogateError, match="cut.json: invalid .* response is missing"):
        surrogate.load(cut)
