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
