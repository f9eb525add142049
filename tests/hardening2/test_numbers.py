"""Numbers that overflow or mean nothing are refused in one line; no numpy warning reaches the terminal."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from folder_checks import one_line


@pytest.fixture
def surface(tmp_path, doe):
    """A quadratic over friction in [10, 50] and mass in [20, 40], fitted exactly."""
    g = np.linspace(-1.0, 1.0, 5)
    a, b = (v.ravel() for v in np.meshgrid(g, g))
    df = pd.DataFrame({"friction": 30 + 20 * a, "mass": 30 + 10 * b,
                       "y": 100 + 30 * a + 10 * b + 5 * a * a})
    df.to_csv(tmp_path / "t.csv", index=False)
    out = tmp_path / "s.json"
    code, _, err = doe("fit", tmp_path / "t.csv", "--factors", "friction,mass", "--response", "y", "--out", out)
    assert code == 0, err
    return out


@pytest.mark.parametrize("value", ["1e308", "-1e308", "3e7"])
def test_a_value_beyond_any_sense_of_the_range_is_one_line(surface, doe, value):
    code, out, err = doe("limit", surface, "--solve", "friction", "--target", "120", "--set", f"mass={value}")
    line = one_line(err)
    assert code == 2 and "half-ranges from the design range [20, 40]" in line, line
    assert "nan" not in out and "overflow" not in err


def test_a_far_but_finite_value_is_an_extrapolation_not_an_error(surface, doe):
    code, out, err = doe("limit", surface, "--solve", "friction", "--target", "120", "--set", "mass=1000")
    assert code == 0, err
    assert "warning: overflow" not in err and "RuntimeWarning" not in err


@pytest.mark.parametrize("grid, needle", [
    ("mass=1e308:-1e308:3", "|hi - lo| overflows"),
    ("mass=20:40:10000000000", "n = 10,000,000,000 values; a --set grid spans at most 100,000 points"),
    ("mass=20:40:100000000", "n = 100,000,000 values"),
])
def test_a_grid_is_refused_from_its_ends_and_n_alone(surface, doe, grid, needle):
    code, _, err = doe("limit", surface, "--solve", "friction", "--target", "120", "--set", grid)
    line = one_line(err)
    assert code == 2 and needle in line and "array" not in line, line


def test_grids_that_multiply_past_the_cap_are_refused(surface, doe):
    code, _, err = doe("limit", surface, "--solve", "mass", "--target", "120",
                       "--set", "friction=10:50:1000", "--set", "friction=10:50:1000")
    assert code == 2
    code, _, err = doe("window", surface, "--solve", "friction", "--target", "120", "--set", "mass=20:40:100001")
    assert code == 2 and "at most 100,000" in one_line(err)


@pytest.mark.parametrize("level", ["1e-300", "0", "0.3", "1", "1.5", "-0.95"])
def test_confidence_outside_its_range_is_refused(surface, doe, level):
    code, _, err = doe("limit", surface, "--solve", "friction", "--target", "120", "--set", "mass=30",
                       "--confidence", level)
    line = one_line(err)
    assert code == 2 and f"--confidence {level}: expected a level in (0.5, 1), e.g. 0.95" in line, line


def test_a_confidence_inside_the_range_answers(surface, doe):
    code, out, err = doe("limit", surface, "--solve", "friction", "--target", "120", "--set", "mass=30",
                         "--confidence", "0.999")
    assert code == 0, err
    assert "bound:" in out


@pytest.fixture
def boxcox_doc(tmp_path, doe):
    """A Box-Cox quadratic fitted to y = exp(4 + 0.3 a + 0.2 b^2) (lambda near 0), as a document."""
    import json

    g = np.linspace(-1.0, 1.0, 5)
    a, b = (v.ravel() for v in np.meshgrid(g, g))
    pd.DataFrame({"a": a, "b": b, "y": np.exp(4 + 0.3 * a + 0.2 * b * b)}).to_csv(tmp_path / "t.csv", index=False)
    code, _, err = doe("fit", tmp_path / "t.csv", "--factors", "a,b", "--response", "y", "--transform", "boxcox",
                       "--out", tmp_path / "s.json")
    assert code == 0, err
    return json.loads((tmp_path / "s.json").read_text())


def _limit(doe, tmp_path, doc):
    import json

    path = tmp_path / "crafted.json"
    path.write_text(json.dumps(doc))
    return doe("limit", path, "--solve", "a", "--target", "60", "--set", "b=0")


@pytest.mark.parametrize("lam", [0, 0.0])
def test_a_box_cox_lambda_of_zero_is_the_log_and_answers_right(boxcox_doc, doe, tmp_path, lam):
    boxcox_doc["response"]["boxcox_lambda"] = lam
    code, out, err = _limit(doe, tmp_path, boxcox_doc)
    assert code == 0, err
    # y = 60 where 4 + 0.3 a = ln 60 at b = 0
    assert float(out.split("value:", 1)[1].split()[0]) == pytest.approx((np.log(60) - 4) / 0.3, abs=1e-3)


@pytest.mark.parametrize("lam, intercept, needle", [
    (0.0, 800.0, "exp() of the Box-Cox (lambda = 0) predictions is not finite"),
    (0.5, -10.0, "(lambda eta + 1)^(1/lambda) is undefined"),
    (-0.5, 10.0, "(lambda eta + 1)^(1/lambda) is undefined"),
])
def test_a_box_cox_document_that_cannot_be_evaluated_is_refused_at_load(boxcox_doc, doe, tmp_path, lam,
                                                                        intercept, needle):
    boxcox_doc["response"]["boxcox_lambda"] = lam
    boxcox_doc["model"]["coefficients_coded"][0] = intercept
    code, out, err = _limit(doe, tmp_path, boxcox_doc)
    line = one_line(err)
    assert code == 2 and needle in line and "crafted.json" in line, line
    assert out == ""


def test_a_coding_whose_width_overflows_is_named(tmp_path, doe):
    g = np.linspace(-1.0, 1.0, 5)
    a, b = (v.ravel() for v in np.meshgrid(g, g))
    pd.DataFrame({"a": a, "b": b, "y": 1 + a + b * b}).to_csv(tmp_path / "t.csv", index=False)
    code, _, err = doe("fit", tmp_path / "t.csv", "--factors", "a,b", "--response", "y",
                       "--coding", "a=-1e308:1e308,b=-1:1")
    assert code == 2 and "--coding item 'a=-1e308:1e308': high - low overflows" in one_line(err)
