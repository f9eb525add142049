"""Design matrices held to pyDOE3 and to textbook CCD facts (Myers & Montgomery, Box & Hunter)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pandas as pd
import pyDOE3
import pytest

from doe.design import design_table, make_design, to_natural
from doe.designs import design_spec as DesignSpec
from doe.designs.ccd import alpha_of
from doe.study import Factor


def factors(k):
    return [Factor(f"x{i}", "-", 10.0 * i, 10.0 * i + 4.0, f"x{i}") for i in range(k)]


def ccd(k, **kw):
    return make_design(DesignSpec("ccd", **kw), factors(k)).to_numpy()


def axial_rows(m):
    return m[np.count_nonzero(m, axis=1) == 1]


@pytest.mark.parametrize("k", [2, 3, 4])
def test_ccd_run_count_is_2k_plus_2k_plus_centres(k):
    for center in [(1, 0), (2, 3), (0, 0)]:
        m = ccd(k, center=center)
        assert m.shape == (2**k + 2 * k + sum(center), k)


def test_rotatable_alpha_k3_is_fourth_root_of_8_and_equals_pydoe3():
    m = ccd(3, alpha="rotatable", center=(2, 2))
    assert np.abs(axial_rows(m)).max() == pytest.approx(1.681793, abs=1e-6)
    assert np.abs(axial_rows(m)).max() == (2**3) ** 0.25
    np.testing.assert_array_equal(m, pyDOE3.ccdesign(3, center=(2, 2), alpha="r", face="ccc"))


@pytest.mark.parametrize("k", [2, 3, 4])
def test_rotatable_design_meets_box_hunter_moment_condition(k):
    # rotatability: [iiii] = 3 [iijj] for every i != j (Box & Hunter 1957)
    m = ccd(k, alpha="rotatable")
    for i, j in itertools.combinations(range(k), 2):
        assert np.sum(m[:, i] ** 4) == pytest.approx(3 * np.sum(m[:, i] ** 2 * m[:, j] ** 2))


def test_face_centred_alpha_is_one_and_three_levels():
    m = ccd(3, face="faced", center=(1, 0))
    assert np.abs(axial_rows(m)).max() == 1.0
    for col in m.T:
        assert sorted(set(col)) == [-1.0, 0.0, 1.0]
    np.testing.assert_array_equal(m, pyDOE3.ccdesign(3, center=(1, 0), alpha="r", face="ccf"))


@pytest.mark.parametrize("alpha", ["rotatable", "orthogonal", 1.5])
def test_inscribed_is_circumscribed_divided_by_alpha(alpha):
    spec = DesignSpec("ccd", face="circumscribed", alpha=alpha, center=(3, 2))
    a = alpha_of(spec.options, 3)
    ccc = ccd(3, face="circumscribed", alpha=alpha, center=(3, 2))
    cci = ccd(3, face="inscribed", alpha=alpha, center=(3, 2))
    np.testing.assert_allclose(cci, ccc / a, rtol=0, atol=1e-15)
    assert np.abs(cci).max() == pytest.approx(1.0)


def test_orthogonal_is_pydoe3_orthogonal_blocking_alpha():
    # FACTS.md: 1.825742 for n = 3 with center = (4, 4)
    m = ccd(3, alpha="orthogonal", center=(4, 4))
    a = np.abs(axial_rows(m)).max()
    assert a == pytest.approx(1.825742, abs=1e-6)
    assert a == pytest.approx(math.sqrt(3 * (1 + 4 / 6) / (1 + 4 / 8)))
    np.testing.assert_array_equal(m, pyDOE3.ccdesign(3, center=(4, 4), alpha="o", face="ccc"))


def test_numeric_alpha_scales_only_the_axial_rows():
    m = ccd(3, alpha=1.5, center=(1, 1))
    ref = pyDOE3.ccdesign(3, center=(1, 1), alpha="r", face="ccc")
    axial = np.count_nonzero(ref, axis=1) == 1
    np.testing.assert_array_equal(m[~axial], ref[~axial])
    np.testing.assert_array_equal(np.abs(m[axial]).max(axis=1), 1.5)
    # a numeric alpha equal to the rotatable one reproduces pyDOE3's matrix bit for bit
    np.testing.assert_array_equal(ccd(3, alpha=8**0.25, center=(1, 1)), ref)


def test_box_behnken_k3_has_12_edge_midpoints_plus_centres():
    m = make_design(DesignSpec("box-behnken", center=3), factors(3)).to_numpy()
    assert m.shape == (12 + 3, 3)
    np.testing.assert_array_equal(m, pyDOE3.bbdesign(3, center=3))
    edges = m[:12]
    assert (np.count_nonzero(edges, axis=1) == 2).all()  # no corners, no axial points


def test_full_factorial_levels_are_equally_spaced_in_coded_units():
    m = make_design(DesignSpec("full-factorial", levels=(2, 3, 4)), factors(3)).to_numpy()
    assert m.shape == (24, 3)
    assert sorted(set(m[:, 2])) == pytest.approx([-1, -1 / 3, 1 / 3, 1])
    assert len({tuple(r) for r in m}) == 24


def test_lhs_is_latin_and_reproducible_from_its_seed():
    spec = DesignSpec("lhs", runs=10, seed=3)
    a = make_design(spec, factors(3)).to_numpy()
    np.testing.assert_array_equal(a, make_design(spec, factors(3), seed=99).to_numpy())
    np.testing.assert_array_equal(a, 2 * pyDOE3.lhs(3, samples=10, seed=3) - 1)
    for col in a.T:  # exactly one point in each of the 10 strata
        assert sorted(np.floor((col + 1) / 2 * 10).astype(int)) == list(range(10))


def test_to_natural_maps_minus_one_and_one_to_low_and_high():
    fs = factors(3)
    coded = make_design(DesignSpec("ccd", face="faced"), fs)
    nat = to_natural(coded, fs)
    for f in fs:
        assert nat[f.name].min() == f.low and nat[f.name].max() == f.high
    table = design_table(coded, fs)
    assert list(table.columns) == ["run_id", "x0", "x1", "x2", "x0_coded", "x1_coded", "x2_coded"]
    assert table.run_id.tolist() == list(range(1, len(coded) + 1))


def _textbook_natural(x, f):
    """Myers & Montgomery's coding inverted: x = (xi - c) / h, so xi = c + x (hi - lo) / 2."""
    return 0.5 * (f.low + f.high) + x * 0.5 * (f.high - f.low)


@pytest.mark.parametrize("spec", [
    DesignSpec("ccd", face="circumscribed", alpha="rotatable", center=(2, 1)),
    DesignSpec("ccd", face="inscribed", alpha="orthogonal", center=(1, 2)),
    DesignSpec("ccd", alpha=1.3, center=(1, 1)),
    DesignSpec("box-behnken", center=2),
    DesignSpec("full-factorial", levels=(3, 4, 5)),
    DesignSpec("lhs", runs=11, seed=4),
], ids=["ccc", "cci", "numeric-alpha", "bbd", "ff", "lhs"])
def test_design_table_natural_and_coded_columns_obey_the_textbook_coding(spec):
    """Every row, axial and interior points included: natural = c + coded (hi - lo) / 2."""
    fs = [Factor("friction", "N*m", 15.0, 45.0, "friction"), Factor("mass", "kg", 20.0, 40.0, "payload_mass"),
          Factor("acceleration", "m/s^2", 0.6, 2.0, "acceleration")]
    coded = make_design(spec, fs)
    table = design_table(coded, fs)
    interior = 0
    for f in fs:
        x = table[f"{f.name}_coded"].to_numpy()
        np.testing.assert_array_equal(x, coded[f.name].to_numpy())
        np.testing.assert_allclose(table[f.name], _textbook_natural(x, f), rtol=1e-15, atol=1e-13)
        interior += int(np.sum(np.abs(np.abs(x) - 1.0) > 1e-9))
    assert interior > 0  # rows off +-1 exist: the formula itself is exercised, not the typed levels


def test_rotatable_ccd_axial_points_in_natural_units():
    fs = [Factor("friction", "N*m", 15.0, 45.0, "friction"), Factor("mass", "kg", 20.0, 40.0, "payload_mass"),
          Factor("acceleration", "m/s^2", 0.6, 2.0, "acceleration")]
    nat = to_natural(make_design(DesignSpec("ccd", alpha="rotatable", center=(1, 1)), fs), fs)
    alpha = 8 ** 0.25
    # the shipped cable-lift CCD's axial friction levels: 30 -+ 1.682 * 15 N*m
    assert sorted(set(np.round(nat.friction, 9)))[0] == pytest.approx(30.0 - 15.0 * alpha)
    assert sorted(set(np.round(nat.friction, 9)))[-1] == pytest.approx(30.0 + 15.0 * alpha)
    assert sorted(set(np.round(nat.acceleration, 9)))[0] == pytest.approx(1.3 - 0.7 * alpha)
    assert nat.mass.max() == pytest.approx(30.0 + 10.0 * alpha)
    # a coded interior point maps linearly: x = 0.25 -> c + h / 4
    quarter = pd.DataFrame({"friction": [0.25, -0.5], "mass": [-0.75, 0.1], "acceleration": [0.0, 0.9]})
    np.testing.assert_allclose(to_natural(quarter, fs).to_numpy(),
                               [[33.75, 22.5, 1.3], [22.5, 31.0, 1.3 + 0.9 * 0.7]], rtol=1e-14)


def test_validation_points_are_a_latin_hypercube_inside_the_region_in_natural_units():
    from doe.design import validation_points

    fs = [Factor("friction", "N*m", 15.0, 45.0, "friction"), Factor("mass", "kg", 20.0, 40.0, "payload_mass")]
    v = validation_points(fs, 10, seed=5)
    for f in fs:
        u = (v[f.name].to_numpy() - f.low) / (f.high - f.low)
        assert sorted(np.floor(u * 10).astype(int)) == list(range(10)), f.name  # one point per stratum
    np.testing.assert_array_equal(v.to_numpy(), validation_points(fs, 10, seed=5).to_numpy())
    assert not np.array_equal(v.to_numpy(), validation_points(fs, 10, seed=6).to_numpy())
